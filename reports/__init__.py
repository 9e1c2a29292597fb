"""The documents: Markdown tables, figures and the generated blocks of the docs.

The top library floor (``../shared/LAYOUT.md``): it reads what the floors below compute
(``baselines`` design checks, ``agents`` benchmarks and searches) and writes it down, so
nothing below it imports it.  ``reports.markdown`` holds the one table helper and the
rule for replacing a generated block between markers, ``reports.style`` the one figure
style; the command lines:

* ``python -m reports.qft``, ``python -m reports.mu``, ``python -m reports.smith_wang``:
  the seed papers' design checks (``baselines.qft_checks``, ``baselines.mu_checks``,
  ``baselines.smith_wang_checks``) as tables and figures in docs/baselines.md;
* ``python -m reports.figures``: the comparison figures of baselines and agents;
* ``python -m reports.benchmark`` and ``python -m reports.search``: ``agents.benchmark``
  and ``agents.search`` with their tables written into a doc (``--write``).

Tables need pandas and tabulate (the ``train`` extra), figures matplotlib (``plot``).
"""
