"""Packaged ontology YAML; see agrilogic.ontology."""
