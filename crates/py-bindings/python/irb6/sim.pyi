from typing import Any, Callable, Mapping, Optional, Sequence, Tuple, Union

from ._irb6 import AxisConfig, Scenario as Scenario, ScenarioError as ScenarioError, SimError as SimError
from .env import ContactEnv as ContactEnv, ContactVectorEnv as ContactVectorEnv

DEFAULT_MAX_STEP_MM: float

def builtins() -> list[str]: ...
def live_state_fields() -> list[tuple[str, str, int, str]]: ...
def run(
    scenario: Union[Scenario, str],
    seed: Optional[int] = None,
    out_dir: Optional[str] = None,
    record_bus: bool = False,
    controller: Optional[Callable[[dict[str, Any]], float]] = None,
    max_step_mm: float = 0.5,
) -> dict[str, Any]: ...
def law_config(scenario: Union[Scenario, str], variant: int = 0) -> Tuple[AxisConfig, float]: ...
def replay(
    path: str,
    changes: Union[Mapping[str, Any], Sequence[str], None] = None,
    scenario: Union[Scenario, str, None] = None,
    out_dir: Optional[str] = None,
) -> dict[str, Any]: ...
def sweep(
    scenario: Union[Scenario, str],
    changes: Sequence[Mapping[str, Any]],
    seed: Optional[int] = None,
    client: Any = None,
) -> list[dict[str, Any]]: ...
