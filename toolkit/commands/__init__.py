"""CLI verbs: one module per verb, discovered at start-up.

Each module defines ``VERB`` (str), ``HELP`` (one line), ``add_arguments(parser)`` and
``run(args) -> dict | None``. The returned dict is what ``--json PATH`` writes; ``toolkit.cli`` adds
``--json`` to every verb and turns ``ToolkitError`` into one clear message and exit status 2.
Verb modules parse arguments and call one library function; they hold no numerics. A verb whose run completed
but failed sets ``args.exit_status`` (``NOT_CONVERGED`` for an estimation that did not converge); ``toolkit.cli``
returns it after writing the JSON.
"""

NOT_CONVERGED = 3  # exit status of an estimation that did not converge (its results are still printed and written)
