# The in-house executor (issue 3).
