from typing import Any, Mapping, Optional, Sequence, Union

from ._irb6 import Scenario as Scenario, ScenarioError as ScenarioError, SimError as SimError

def builtins() -> list[str]: ...
def live_state_fields() -> list[tuple[str, str, int, str]]: ...
def run(
    scenario: Union[Scenario, str],
    seed: Optional[int] = None,
    out_dir: Optional[str] = None,
    record_bus: bool = False,
) -> dict[str, Any]: ...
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
