"""Packaged rule files (the .lp files beside this one); see agrilogic.rules."""
