"""Loading a scenario file: strict YAML, the schema, then the semantic checks.

Every failure is a ScenarioError whose problems read `file:line: field.path: what was expected`.
"""

from __future__ import annotations

from pathlib import Path

from pydantic import ValidationError

from activeobs.core.errors import ScenarioError
from activeobs.scenario.checks import MIGRATE_HINT, check_scenario, version_problem
from activeobs.scenario.migrate import version_1_keys
from activeobs.scenario.problems import Problem, format_loc
from activeobs.scenario.schema import SCHEMA_VERSION, Scenario
from activeobs.scenario.schema_errors import translate_errors
from activeobs.scenario.yaml_io import YamlDocument, dump_yaml, read_yaml

# A scenario file may be at most this large: it is refused before it is parsed. A world of 5,000
# places (the most the schema allows) and as many objects takes about 2 MB.
MAX_SCENARIO_BYTES = 4 * 1024 * 1024

# Package data, next to this subpackage: activeobs/scenarios/<name>.yaml.
_PACKAGED_DIR = Path(__file__).resolve().parent.parent / "scenarios"
_SUFFIX = ".yaml"


def packaged_scenarios() -> tuple[str, ...]:
    """Names of the scenarios shipped with activeobs, sorted."""
    return tuple(sorted(p.stem for p in _PACKAGED_DIR.glob(f"*{_SUFFIX}")))


def default_scenario_path() -> Path:
    """The paper's library scenario, as shipped."""
    return _PACKAGED_DIR / f"library{_SUFFIX}"


def resolve_scenario_path(path_or_name: str | Path) -> Path:
    """A file path as given, or a bare name (`library`) of a packaged scenario.

    An existing file wins over a packaged name, so `./library` is always that file.
    """
    path = Path(path_or_name)
    if path.is_file():
        return path
    text = str(path_or_name)
    is_bare_name = path.suffix == "" and path.name == text
    if is_bare_name and (_PACKAGED_DIR / f"{text}{_SUFFIX}").is_file():
        return _PACKAGED_DIR / f"{text}{_SUFFIX}"
    known = ", ".join(packaged_scenarios())
    if path.exists():
        problem = f"{text}: not a file"
    elif is_bare_name:
        problem = f"{text}: no such file, and no packaged scenario of that name ({known})"
    else:
        problem = f"{text}: no such file"
    raise ScenarioError(text, [problem])


def load_scenario(path: str | Path) -> Scenario:
    """Read, validate and check a scenario file (or a packaged scenario by name).

    Raises ScenarioError listing every problem found, one line each.
    """
    file = resolve_scenario_path(path)
    source = str(file)
    try:
        with file.open("rb") as handle:
            data = handle.read(MAX_SCENARIO_BYTES + 1)  # no more, however large the file
    except OSError as exc:
        raise ScenarioError(source, [f"{source}: cannot read: {exc.strerror}"]) from None
    if len(data) > MAX_SCENARIO_BYTES:
        raise ScenarioError(source, [_too_large(source)])
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(source, [f"{source}: not UTF-8 text ({exc.reason})"]) from None
    return parse_scenario(text, source, base_dir=file.parent)


def _too_large(source: str) -> str:
    return (
        f"{source}: larger than {MAX_SCENARIO_BYTES // (1024 * 1024)} MiB; a scenario file may "
        f"have at most {MAX_SCENARIO_BYTES:,} bytes"
    )


def parse_scenario(
    text: str, source: str = "<string>", *, base_dir: Path | None = None
) -> Scenario:
    """Validate and check scenario YAML text; `source` names it in messages. A domain given as
    a relative folder is found from `base_dir` (the scenario file's folder)."""
    if len(text) > MAX_SCENARIO_BYTES or len(text.encode("utf-8")) > MAX_SCENARIO_BYTES:
        raise ScenarioError(source, [_too_large(source)])
    document = read_yaml(text, source)
    data = document.data
    if data is None:
        raise ScenarioError(source, [f"{source}: the file is empty; expected a scenario mapping"])
    if not isinstance(data, dict):
        raise ScenarioError(
            source,
            [_render(document, Problem((), "expected a mapping of scenario sections"))],
        )
    version = data.get("schema_version", SCHEMA_VERSION)
    if isinstance(version, int) and not isinstance(version, bool) and version != SCHEMA_VERSION:
        # Other versions may have other fields: do not bury this under schema errors.
        raise ScenarioError(source, [_render(document, version_problem(version))])
    v1_keys = version_1_keys(data)
    if "schema_version" not in data and v1_keys:
        # Version 1 had schema_version default to 1, so its files often leave it out.
        problem = Problem(
            (),
            f"no schema_version, and {', '.join(v1_keys)} are version 1 keys; this activeobs "
            f"reads version {SCHEMA_VERSION} ({MIGRATE_HINT})",
        )
        raise ScenarioError(source, [_render(document, problem)])
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as exc:
        problems = translate_errors(exc.errors(include_url=False), Scenario)
        raise ScenarioError(source, _render_all(document, problems)) from None
    scenario = _resolve_domain(scenario, base_dir)
    problems = check_scenario(scenario)
    if problems:
        raise ScenarioError(source, _render_all(document, problems))
    return scenario


def _resolve_domain(scenario: Scenario, base_dir: Path | None) -> Scenario:
    """A domain folder named relative to the scenario file, made absolute: the scenario then
    means the same wherever it is read from (an experiment folder keeps a copy), and never
    means a folder of the working directory. Only a bare name found nowhere stays as it is, so
    that its error can suggest a registered domain."""
    from activeobs.domains.registry import domain_names

    if scenario.domain in domain_names() or base_dir is None:
        return scenario
    folder = Path(scenario.domain)
    if folder.is_absolute():
        return scenario
    here = base_dir / folder
    if here.is_dir() or folder.name != scenario.domain or folder.exists():
        return scenario.model_copy(update={"domain": str(here.resolve())})
    return scenario


def dump_scenario(scenario: Scenario) -> str:
    """Every field of `scenario` as YAML that `parse_scenario` reads back to an equal Scenario."""
    return dump_yaml(scenario.model_dump(mode="json", by_alias=True))


def _render_all(document: YamlDocument, problems: list[Problem]) -> list[str]:
    """Problems in file order (stable for one line), each as one line of text."""
    located = [(document.line_of(p.loc) or 0, i, p) for i, p in enumerate(problems)]
    return [_render(document, p) for _, _, p in sorted(located, key=lambda t: (t[0], t[1]))]


def _render(document: YamlDocument, problem: Problem) -> str:
    line = document.line_of(problem.loc)
    where = f"{document.source}:{line}" if line is not None else document.source
    return f"{where}: {format_loc(problem.loc)}: {problem.message}"
