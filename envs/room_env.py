"""``VisNav-Room-v0``: DMHouse's task (the paper's Table 2) in PyBullet: one room, its objects
redrawn every 50 episodes, the goal one room cell in front of an object."""

from __future__ import annotations

import numpy as np

from sb3_aux.envs.house_env import HouseNavEnv
from sb3_aux.envs.lattice import LatticeGraph
from sb3_aux.envs.room_layout import RoomLayout, generate_room


class RoomNavEnv(HouseNavEnv):
    """Navigate DMHouse's room (:mod:`sb3_aux.envs.room_layout`) to the pose facing the object of
    the goal image, then terminate. The house environment's parameters and contract, a layout
    of the room for a house: ``house_seed`` fixes one layout, else ``house_split`` draws one from
    the training layouts (seeds >= 100) or the evaluation layouts 0-99 every
    ``episodes_per_house`` episodes (DMHouse: 50)."""

    def _generate(self, seed: int) -> RoomLayout:
        return generate_room(seed)

    def _goal_candidates(self, layout: RoomLayout, graph: LatticeGraph) -> np.ndarray:
        """The pose facing each object from the room cell in front of it (DMHouse's goals)."""
        return np.unique([graph.state_of((i, j), heading) for i, j, heading in layout.goal_poses])
