# Workers are Ray actors on the cluster of the ray group (ray.address=local|auto|host:port); docs/scaling.md.
kind: ray
