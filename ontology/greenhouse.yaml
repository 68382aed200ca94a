# Task-relevant greenhouse ontology (paper Table 2) and the deterministic
# mappings that g(.) applies when FACTs are built (Eqs. 16-17).
# Every token the tools accept comes from this file; anything else is an
# input error naming the token and where it was found.
version: 1

# Object classes Omega.
classes: [fruit, leaf, stem, pedicel]

# Attribute vocabularies A, by kind.
attributes:
  ripeness: [ripe, unripe]
  rigidity: [rigid, flexible]
  colour: [red, green, yellow]

# Relation predicates R. All are subject-centric (Section 3.2.3):
#   <i, occluded, j>     i is occluded BY j (j is the occluder)
#   <i, attached_to, j>  i is physically attached to j
#   <i, near, j>         i lies within a local neighbourhood of j
#   <i, in_front_of, j>  i is closer to the camera than j
relations: [occluded, attached_to, near, in_front_of]

# Tasks T (idle = nothing to do) and motion primitives Xi.
tasks: [harvest, prune, thin, idle]
primitives: [approach, push]
arms: [primary, secondary]

# Eq. (16): colour -> ripeness, for fruit only.
ripeness_from_colour:
  applies_to: [fruit]
  map: {red: ripe, green: unripe, yellow: unripe}

# Eq. (17): class -> rigidity. Never learned, never taken from the input.
rigidity_from_class: {leaf: flexible, stem: rigid, pedicel: rigid, fruit: rigid}

# Attribute kinds a scene may state directly (rigidity is always derived).
input_attribute_kinds: [colour, ripeness]
