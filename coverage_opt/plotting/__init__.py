"""Drawing functions, one module per stage (``cover``, ``patrol``, ``trajectory``, ...).

Every ``draw_*(ax, obj, ...)`` takes a matplotlib ``Axes``, returns the artists it made and
never calls ``show`` or ``savefig``. matplotlib is imported only when these modules are.
"""
