% =============================================================================
% verify/precondition.lp -- PSR: what must hold before each decision and step.
% Voice: violation(Code, Step, Object, Detail); Step 0 = the whole plan.
% =============================================================================

% -----------------------------------------------------------------------------
% The task and its target
% -----------------------------------------------------------------------------
% A task that acts (harvest, prune, thin) needs a target.
violation(missing_target, 0, none, T) :- cand_task(T), acting_task(T), not cand_target(_).
violation_kind(missing_target, precondition, error,
    "task {detail} needs a target_id; choose an object from the FACT set").

% The target must be of the class the task acts on (harvest/thin: fruit, prune: leaf).
violation(target_wrong_class, 0, T, obj(T, C)) :-
    cand_task(K), task_target_class(K, C), cand_target(T), known(T), not obj(T, C).
violation_kind(target_wrong_class, precondition, error,
    "target {object} is a {class}, but the task needs the FACT {detail}; pick a target of that class or change the task").

% The target must carry the attribute the task needs (harvest: ripe, thin: unripe).
violation(target_missing_attribute, 0, T, attr(T, A)) :-
    cand_task(K), task_target_attr(K, A), task_target_class(K, C), cand_target(T), obj(T, C),
    not attr(T, A).
violation_kind(target_missing_attribute, precondition, error,
    "target {object} lacks the FACT {detail} that the task requires; pick a target that has it or change the task").

% An idle decision has no target.
violation(idle_with_target, 0, T, none) :- cand_task(idle), cand_target(T).
violation_kind(idle_with_target, precondition, error,
    "task idle must have target_id null, but it names object {object}").

% An idle decision has no actions.
violation(idle_with_actions, K, none, none) :- cand_task(idle), action_at(K).
violation_kind(idle_with_actions, precondition, error,
    "step {step}: task idle must have no actions; remove this action").

% -----------------------------------------------------------------------------
% Primitive preconditions
% -----------------------------------------------------------------------------
has_target :- cand_target(_).
% The objects that occlude the target.
occludes_target(J) :- cand_target(T), occluder(T, J).
% A push acts only on a flexible object (Eq. 17: only leaves are pushable).
violation(push_not_flexible, K, J, attr(J, flexible)) :- pushed_at(K, J), known(J), not attr(J, flexible).
violation_kind(push_not_flexible, precondition, error,
    "step {step}: push on object {object} ({class}) but the FACT {detail} is missing; only flexible objects may be pushed").

% A push acts only on an object that occludes the target.
violation(push_not_occluder, K, J, rel(target, occluded, J)) :-
    pushed_at(K, J), has_target, known(J), not cand_target(J), not occludes_target(J).
violation_kind(push_not_occluder, precondition, error,
    "step {step}: push on object {object} but the FACT {detail} is missing; push only objects that occlude the target").

% A push never acts on the target itself.
violation(push_on_target, K, T, none) :- pushed_at(K, T), cand_target(T).
violation_kind(push_on_target, precondition, error,
    "step {step}: push on the target {object} itself; push its occluders, then approach it").

% A push displacement lies in [min_push_mm, max_push_mm] (alpha of Eq. 28).
displacement_ok(K) :- cand_displacement(K, D), min_push_mm <= D, D <= max_push_mm.
violation(push_displacement_range, K, J, mm(D)) :- pushed_at(K, J), cand_displacement(K, D), not displacement_ok(K).
violation_kind(push_displacement_range, precondition, error,
    "step {step}: push displacement {detail} on object {object} is outside the admissible range").

% An approach acts only on the target.
violation(approach_not_target, K, J, none) :- cand_action(K, approach, _, J), has_target, not cand_target(J).
violation_kind(approach_not_target, precondition, error,
    "step {step}: approach on object {object}, but the approach must act on the target_id {target}").

% -----------------------------------------------------------------------------
% Cooperation (Eq. 31: cooperation <=> at least one push)
% -----------------------------------------------------------------------------
has_push :- pushed_at(_, _).
% cooperation true needs at least one push.
violation(coop_without_push, 0, none, none) :- cand_coop(1), not has_push.
violation_kind(coop_without_push, precondition, error,
    "cooperation is true but no push is planned; set cooperation false or push a flexible occluder of the target").

% A push needs cooperation true.
violation(push_without_coop, K, J, none) :- cand_coop(0), pushed_at(K, J).
violation_kind(push_without_coop, precondition, error,
    "step {step}: push on object {object} while cooperation is false; set cooperation true or remove the push").

% -----------------------------------------------------------------------------
% Warnings (do not invalidate the plan)
% -----------------------------------------------------------------------------
% The target is occluded by a rigid object that cannot be pushed away.
violation(rigid_occluder, 0, J, rel(T, occluded, J)) :- cand_target(T), occluder(T, J), attr(J, rigid).
violation_kind(rigid_occluder, precondition, warning,
    "target is occluded by the rigid object {object} ({class}), which cannot be pushed ({detail})").

% A flexible occluder of the target is left in place.
violation(unpushed_flexible_occluder, 0, J, rel(T, occluded, J)) :-
    cand_task(K), acting_task(K), cand_target(T), flexible_occluder(T, J),
    not pushed_at(_, J).
violation_kind(unpushed_flexible_occluder, precondition, warning,
    "the flexible occluder {object} ({detail}) is not pushed before the approach").
