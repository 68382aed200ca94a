% =============================================================================
% verify/sequence.lp -- CAS: the order and shape of the primitive sequence.
% Voice: violation(Code, Step, Object, Detail); Step 0 = the whole plan.
% =============================================================================

% Projections of cand_action/4 (they keep the checks linear when a solver
% searches over plans, see generate.lp).
action_at(K) :- cand_action(K, _, _, _).
approach_at(K) :- cand_action(K, approach, _, _).
pushed_at(K, I) :- cand_action(K, push, _, I).
n_actions(N) :- N = #count { K : action_at(K) }.
n_approach(N) :- N = #count { K : approach_at(K) }.

% -----------------------------------------------------------------------------
% Exactly one approach, last
% -----------------------------------------------------------------------------
% A task that acts ends with an approach on its target.
violation(missing_approach, 0, none, T) :- cand_task(T), acting_task(T), n_approach(0).
violation_kind(missing_approach, sequence, error,
    "task {detail} has no approach; end the sequence with one approach by the primary arm on the target").

% Only one approach per plan.
violation(multiple_approach, K, I, none) :- cand_action(K, approach, _, I), approach_at(K0), K0 < K.
violation_kind(multiple_approach, sequence, error,
    "step {step}: a second approach (object {object}); a plan has a single final approach").

% Pushes come before the approach.
violation(push_after_approach, K, I, none) :- pushed_at(K, I), approach_at(K0), K0 < K.
violation_kind(push_after_approach, sequence, error,
    "step {step}: push on object {object} after the approach; move every push before the approach").

% -----------------------------------------------------------------------------
% Pushes
% -----------------------------------------------------------------------------
% No object is pushed more often than max_pushes_per_object (domain.lp; default once).
violation(repeated_push, K, I, none) :-
    pushed_at(K, I), #count { K0 : pushed_at(K0, I), K0 < K } >= max_pushes_per_object.
violation_kind(repeated_push, sequence, error,
    "step {step}: object {object} is pushed again; push each occluder once (a closed-loop revision: at most max_pushes_per_object times)").

% -----------------------------------------------------------------------------
% Arms and length
% -----------------------------------------------------------------------------
% Each primitive runs on its arm: primary approaches, secondary pushes.
violation(wrong_arm, K, I, arm(P, A)) :- cand_action(K, P, Used, I), primitive_arm(P, A), Used != A.
violation_kind(wrong_arm, sequence, error,
    "step {step}: wrong arm for the action on object {object}; {detail} means that primitive must use that arm (primary approaches, secondary pushes)").

% The sequence is at most max_actions long.
violation(too_many_actions, 0, none, max(max_actions)) :- n_actions(N), N > max_actions.
violation_kind(too_many_actions, sequence, error,
    "the plan has more actions than allowed ({detail}); drop pushes that are not needed").
