"""Contract checks for plugins, in the style of Gymnasium's `check_env`.

`check_domain(domain, scenario)` checks that a domain's behavior specs agree with its PDDL and
that it plans the scenario; `check_backend(factory, scenario)` checks that a simulator backend
resets reproducibly and runs, suspends, resumes and cancels goals as the runtime expects. Each
raises one `ContractError` naming the plugin and, for every broken item, what was expected;
what is legal but suspicious is a `ContractWarning`. The package's own domains and simulators
pass both (tests/contract); run them on yours before registering it.
"""

from activeobs.core.errors import ContractError, ContractProblem
from activeobs.plugins.backend_check import check_backend
from activeobs.plugins.domain_check import check_domain, straight_line_travel
from activeobs.plugins.report import ContractWarning

__all__ = [
    "ContractError",
    "ContractProblem",
    "ContractWarning",
    "check_backend",
    "check_domain",
    "straight_line_travel",
]
