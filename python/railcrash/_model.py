"""The frozen pydantic base shared by every railcrash input, and the translation of
pydantic's validation errors into :class:`~railcrash.errors.ScenarioError`."""

from __future__ import annotations

import difflib
from typing import TYPE_CHECKING, Any

from pydantic import BaseModel, ConfigDict, ValidationError

from .errors import ScenarioError


def _path(loc: tuple[Any, ...]) -> str:
    out = ""
    prev: Any = None
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part in _TAGS and prev is not None and not isinstance(prev, int) and prev not in _TAGS:
            # A discriminated union puts its tag ("staged_coupler") after the field name.
            pass
        else:
            out += f".{part}" if out else str(part)
        prev = part
    return out


_TAGS: set[str] = set()


def register_tag(tag: str) -> None:
    """Record a discriminator value so that error paths leave it out."""
    _TAGS.add(tag)


def _field_owners() -> dict[str, set[str]]:
    """Every field name of every railcrash input model, with the models that have it (for
    "did you mean" hints)."""
    owners: dict[str, set[str]] = {}
    todo: list[type] = [Frozen]
    while todo:
        cls = todo.pop()
        for name in getattr(cls, "model_fields", {}):
            owners.setdefault(name, set()).add(cls.__name__)
        todo.extend(cls.__subclasses__())
    return owners


def _unknown_field(name: str, model: type | None) -> str:
    """The hint for a field a model does not have: the model's own close names first; a
    name that is a field of other models says whose (never "did you mean" itself)."""
    own = list(getattr(model, "model_fields", {})) if model is not None else []
    close = difflib.get_close_matches(name, own, n=1, cutoff=0.7)
    if close:
        return f"unknown field (did you mean {close[0]!r}?)"
    owners = _field_owners()
    if name in owners:
        where = f"{model.__name__} has " + ", ".join(own) if model is not None and own else "not here"
        return f"unknown field here ({where}; {name!r} is a field of {', '.join(sorted(owners[name]))})"
    close = difflib.get_close_matches(name, sorted(owners), n=1, cutoff=0.7)
    return "unknown field" + (f" (did you mean {close[0]!r}?)" if close else "")


def scenario_error(err: ValidationError, prefix: str = "", model: type | None = None) -> ScenarioError:
    """One ScenarioError listing every problem as `path = value: expected ...`; `model` is
    the class validated, when known (its fields are the ones to suggest at the top level)."""
    problems: list[dict[str, Any]] = []
    lines: list[str] = []
    for e in err.errors(include_url=False):
        path = _path(tuple(e["loc"]))
        if prefix:
            path = f"{prefix}.{path}" if path else prefix
        msg = str(e["msg"])
        raised = e.get("ctx", {}).get("error")
        if isinstance(raised, ScenarioError) and raised.errors:
            # A law's own check (done in Rust) names its parameter as data: append the
            # parameter to the path where the law sits, without reading the message.
            for p in raised.errors:
                field = f"{path}.{p['field']}" if path and p["field"] else path or p["field"]
                lines.append(f"{field} = {p['value']}: expected {p['expected']}")
                problems.append({"field": field, "value": p["value"], "expected": p["expected"]})
            continue
        value = e.get("input")
        shown = "(missing)" if e["type"] == "missing" else repr(value) if not isinstance(value, dict) else "{...}"
        if len(shown) > 80:
            shown = shown[:77] + "..."
        msg = msg.removeprefix("Value error, ")
        if e["type"] == "extra_forbidden" and e["loc"]:
            msg = _unknown_field(str(e["loc"][-1]), model if len(e["loc"]) == 1 else None)
        lines.append(f"{path or '(top level)'} = {shown}: {msg}")
        problems.append({"field": path, "value": value, "expected": msg})
    head = "invalid input" if len(lines) != 1 else "invalid input:"
    text = lines[0] if len(lines) == 1 else head + "\n  " + "\n  ".join(lines)
    return ScenarioError(text, problems)


if TYPE_CHECKING:
    from pydantic._internal._model_construction import ModelMetaclass
else:
    ModelMetaclass = type(BaseModel)


class _ConvertErrors(ModelMetaclass):
    """Constructing a model directly (``Car(...)``) turns pydantic's ValidationError into a
    ScenarioError. It wraps the class call rather than ``__init__``: pydantic calls an
    overridden ``__init__`` for every nested model while validating, which would convert
    (and garble) the inner errors before the outer paths are known."""

    def __call__(cls, *args: Any, **kwargs: Any) -> Any:
        try:
            return super().__call__(*args, **kwargs)
        except ValidationError as e:
            raise scenario_error(e, model=cls) from None


class Frozen(BaseModel, metaclass=_ConvertErrors):
    """Immutable, strictly checked input. Construction errors are ScenarioErrors."""

    model_config = ConfigDict(
        frozen=True,
        extra="forbid",
        allow_inf_nan=False,
        validate_default=True,
        revalidate_instances="never",
    )

    @classmethod
    def parse(cls, data: Any) -> Any:
        """Validate a plain dict (e.g. from TOML); errors are ScenarioErrors."""
        try:
            return cls.model_validate(data)
        except ValidationError as e:
            raise scenario_error(e, model=cls) from None

    def replace(self, **changes: Any) -> Any:
        """A copy with some fields changed, validated again."""
        data = self.model_dump()
        data.update(changes)
        return type(self).parse(data)
