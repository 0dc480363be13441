"""Datasets: scenario sampler, parallel runner, Parquet writer and reader, data card.

::

    summary = faultgen.dataset.generate(recipe, "data/quick", jobs=2)   # writes DIR (README.md, "Datasets")
    ds = faultgen.dataset.load_dataset("data/quick")                    # .scenarios, .features, .signals
    print(faultgen.dataset.inspect_dataset("data/quick")["report"])
    scenarios = faultgen.dataset.sample_scenarios(recipe)               # the plan, without running it
"""
from importlib import import_module

#: the public names and their modules, imported on first use: ``generate`` runs in a process that
#: needs neither the model nor the solver (the workers simulate), whose import costs a second or two
_EXPORTS = {"Dataset": ".reader", "inspect_dataset": ".reader", "load_dataset": ".reader",
            "generate": ".runner",
            "Scenario": ".sampler", "plan_scenarios": ".sampler", "sample_scenarios": ".sampler",
            "scenario_recipe": ".sampler", "validate_space": ".sampler",
            "LABEL_COLUMNS": ".writer"}

__all__ = ["generate", "inspect_dataset", "load_dataset", "sample_scenarios", "plan_scenarios",
           "scenario_recipe", "validate_space", "Dataset", "Scenario", "LABEL_COLUMNS"]


def __getattr__(name):
    if name in _EXPORTS:
        value = getattr(import_module(_EXPORTS[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
