"""The lectures' exercises and their autograder: ``hoverlab grade LecNN path/to/solution.py``.

Each lecture has 3 exercises (Lecture 5 a 4th, model-free RL; ``Lectures/LecNN_*/exercises/README.md``).
A solution is a Python file that defines one function per exercise; :func:`grade` imports it, checks every
function against an independent reference (closed forms, SciPy, python-control, hoverlab's simulator) and says, for each
exercise, whether it passed and, when not, what is wrong.
"""

from ._core import Exercise as Exercise, ExerciseResult as ExerciseResult, GradeReport as GradeReport
from ._core import Wrong as Wrong, exercises as exercises, grade as grade, parse_lecture as parse_lecture

__all__ = ["Exercise", "ExerciseResult", "GradeReport", "Wrong", "exercises", "grade", "parse_lecture"]
