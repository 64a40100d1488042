"""Pictures of runs: SINR heat maps, result plots, episode GIFs.

Submodules import matplotlib (Agg canvas, no pyplot) and Pillow only inside their functions;
import ``panama.viz.plots``, ``panama.viz.heatmap`` or ``panama.viz.animation`` as needed.
"""
