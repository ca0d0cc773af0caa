from typing import Any, Callable, Optional, Sequence, Union

import gymnasium
import numpy as np
import numpy.typing as npt
from gymnasium.vector import VectorEnv

from ._irb6 import Scenario

F64 = npt.NDArray[np.float64]
RewardFn = Callable[[F64, F64, F64, dict[str, Any]], float]

OBS_FIELDS: tuple[str, ...]
ACTIONS: dict[str, Any]
OBS_BOUNDS: dict[str, tuple[float, float]]
OBS3_FIELDS: tuple[str, ...]
ACTIONS3: dict[str, Any]
OBS3_BOUNDS: dict[str, tuple[float, float]]

def default_reward(obs: F64, prev_obs: F64, effort_weight_per_mm: float = 10.0) -> Any: ...

class ContactEnv(gymnasium.Env):
    scenario: Scenario
    action_kind: str
    axes: int
    obs_fields: tuple[str, ...]
    reward_fn: Optional[RewardFn]
    effort_weight_per_mm: float
    def __init__(
        self,
        scenario: Union[Scenario, str],
        action: str = "correction_mm",
        *,
        variant: int = 0,
        max_step_mm: float = 0.5,
        reward_fn: Optional[RewardFn] = None,
        effort_weight_per_mm: float = 10.0,
    ) -> None: ...
    @property
    def episode_cycles(self) -> int: ...
    def reset(
        self, *, seed: Optional[int] = None, options: Optional[dict[str, Any]] = None
    ) -> tuple[F64, dict[str, Any]]: ...
    def step(self, action: Any) -> tuple[F64, float, bool, bool, dict[str, Any]]: ...

class ContactVectorEnv(VectorEnv):
    scenario: Scenario
    axes: int
    reward_fn: Optional[RewardFn]
    effort_weight_per_mm: float
    def __init__(
        self,
        scenario: Union[Scenario, str],
        num_envs: int,
        action: str = "correction_mm",
        *,
        variant: int = 0,
        max_step_mm: float = 0.5,
        reward_fn: Optional[RewardFn] = None,
        effort_weight_per_mm: float = 10.0,
    ) -> None: ...
    def reset(
        self,
        *,
        seed: Union[int, Sequence[int], None] = None,
        options: Optional[dict[str, Any]] = None,
    ) -> tuple[F64, dict[str, Any]]: ...
    def step(self, actions: Any) -> tuple[F64, F64, npt.NDArray[np.bool_], npt.NDArray[np.bool_], dict[str, Any]]: ...
