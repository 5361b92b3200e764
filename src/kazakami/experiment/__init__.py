"""The paper's experiments in one command: a plan of runs, their execution (reusing finished
runs, resuming stopped ones, in parallel processes on request) and the comparison report."""

from .execute import ExperimentError, run_experiment
from .plans import EXPERIMENTS, Experiment, plan_for

__all__ = ["EXPERIMENTS", "Experiment", "ExperimentError", "plan_for", "run_experiment"]
