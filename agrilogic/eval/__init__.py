"""Evaluation (the paper's Section 4): a campaign of closed-loop trials -> records -> metrics -> report.

The subpackages are the campaign's own steps, each importing only the ones above it here:

* ``records`` — one evaluated trial as a checked value (``record.TrialRecord``) and the two ways to
  read a run: the JSON Lines log (``log``, written by ``log_writer``) and the plain CSV table
  (``table``, read as bounded text by ``csv_text``).
* ``trial`` — one closed-loop trial, in the order it runs: ``spec`` -> ``observe`` -> ``plan``
  (+ ``screening``, ``confidence``) -> ``run`` (with ``resources``, ``execution``); out comes one record per
  planner, built typed by ``record_build`` (``records.trial_json.TrialJson``).
* ``metrics`` — counts over records: ``rate`` (Rate, Mean), ``section4`` (every metric),
  ``measured`` (what a ``--no-execute`` run did not measure), ``breakdown``, ``attribution``,
  ``sgg_recall`` (the admitted relations' recall), ``paper`` (the published numbers).
* ``campaign`` — N trials x planners into one log: ``definition``, ``runner``, ``executors``,
  ``progress``, ``sweep``, and ``cli`` (``agrilogic campaign``).
* ``replay`` — the logged trials re-planned: ``replanner``, ``oracle``, ``counterfactual``, ``summary``.
* ``report`` — ``planner_split`` groups records by planner; ``tables``, ``versus``, ``readings``,
  ``writer``, ``multi_planner``, ``plots``, ``html`` (+ ``html_filters``) and ``terminal`` render;
  ``cli`` adds ``agrilogic report``.
* ``results`` — ``agrilogic results``: every results row's campaign, then RESULTS.md.

See docs/evaluation.md.
"""
