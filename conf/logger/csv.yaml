# CSV only.
backends: [csv]
