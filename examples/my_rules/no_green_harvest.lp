% Never harvest next to a green fruit (example of a user check).
violation(harvest_near_green, 0, T, rel(T, near, G)) :- cand_task(harvest), cand_target(T), rel(T, near, G), attr(G, green).
violation_kind(harvest_near_green, precondition, error, "target {object} is near a green fruit: {detail}").
