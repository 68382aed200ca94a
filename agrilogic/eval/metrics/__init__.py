"""The Section 4 metrics as counts over trial records, with their numerators and denominators.

In: a sequence of :class:`~agrilogic.eval.records.record.TrialRecord`. Out: frozen values
(:class:`~agrilogic.eval.metrics.rate.Rate`, :class:`~agrilogic.eval.metrics.rate.Mean`,
:class:`~agrilogic.eval.metrics.measured.NotMeasured`), the breakdown tables (Tables 8, 10, 11),
the cooperation-flip attribution (Table 9), the admitted relations' recall, and the paper's
published numbers to set them beside. Nothing here renders or writes files.
"""
