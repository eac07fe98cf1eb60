"""The one error a request or an input is refused with.

:class:`InputError` is what the planner raises for something it was given: a scenario file
(scenario.ScenarioError), an argument or option, a request no plan can meet
(feasibility.Infeasible). Its message names the file or field, the value and why. The command
line exits 2 on it and the ROS node answers BAD_REQUEST; any other exception out of the planner
is a bug, reported as an internal error (exit 3), never as the user's input.
"""


class InputError(ValueError):
    """An input or request the planner refuses, with the field, the value and why."""
