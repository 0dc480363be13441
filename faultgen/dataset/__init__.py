"""Datasets: scenario sampler, parallel runner, Parquet writer and reader, data card.

::

    summary = faultgen.dataset.generate(recipe, "data/quick", jobs=2)   # writes DIR (README.md, "Datasets")
    ds = faultgen.dataset.load_dataset("data/quick")                    # .scenarios, .features, .signals
    print(faultgen.dataset.inspect_dataset("data/quick")["report"])
    scenarios = faultgen.dataset.sample_scenarios(recipe)               # the plan, without running it
"""
from .reader import Dataset, inspect_dataset, load_dataset
from .runner import generate
from .sampler import Scenario, plan_scenarios, sample_scenarios, scenario_recipe, validate_space
from .writer import LABEL_COLUMNS

__all__ = ["generate", "inspect_dataset", "load_dataset", "sample_scenarios", "plan_scenarios",
           "scenario_recipe", "validate_space", "Dataset", "Scenario", "LABEL_COLUMNS"]
