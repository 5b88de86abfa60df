"""Gymnasium environments of the paper's world: ``traversa/Scene-v0`` (one scene, one
interaction) and ``traversa/Room-v0`` (the room, never reset, truncated after n actions).

Importing the package registers both (``traversa.envs.registration``): the one package
``__init__`` that holds code, so that ``import traversa.envs`` is all ``gymnasium.make``
needs, as Gymnasium's conventions have it (tests/test_layout.py allows it by name).
"""

from traversa.envs import registration as _registration  # noqa: F401
