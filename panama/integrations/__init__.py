"""Adapters to outside frameworks that need their own (optional) packages.

``panama.integrations.benchmarl``: a BenchMARL task for :class:`~panama.env.PanamaEnv`. The
Gymnasium and PettingZoo adapters live beside the env (``panama.env.gym``,
``panama.env.pettingzoo``). Nothing here is imported by ``import panama``.
"""
