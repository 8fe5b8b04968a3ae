"""The course tooling: the figures (the only code that draws), the widgets' functions, the
exercise checks, building, releasing and grading the notebooks, and the grading sandbox.
Imports anything below it."""
