"""DQfD (deep Q-learning from demonstrations) as this project uses it: at the start of a stage,
the project's planners solve instances of the stage's own generator, their plans are stepped in
the env (so every observation and reward is the env's own), the episodes go first into the
replay buffer, protected, and the Q-network pretrains on them alone before collection starts;
the loss's large-margin term (``training.loss``) then keeps the expert's actions on top.

- ``demos``: the ``demos`` config and :func:`~panama.training.dqfd.demos.expert_rollouts`.
- ``replay``: plans become actions, stepped in the env.
- ``starts``: where demonstrations start (resets, or where a pretrained policy stalls).
- ``pretraining``: demonstrations into the buffer, then the pretraining updates.

Nothing is imported here: ``training.config`` reads the config from ``demos``, and
``pretraining`` reads ``training.config`` back.
"""
