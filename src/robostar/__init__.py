"""robostar: the application on top of the stages.

- ``cli``: the ``robostar`` command (text -> tokens -> motion -> robot, offline);
- ``supervisor``: starts, watches, respawns and stops the node processes (``scripts/launch.py``);
- ``plots``: the pictures (token pyramids, curves, tracking).

``scripts/`` holds thin entry points over these and the stage packages.
"""

__all__: list[str] = []
