% =============================================================================
% generate.lp -- the space of plans: choice rules over every claim a plan can
% make (task, target, cooperation, each action, each evidence item), tested by
% the verifier's own rules in verify/*.lp. No check is restated here: the only
% test is that no error-severity violation/4 is derived.
%
% Generate -> (Define: verify/*.lp) -> Test -> Display, as in Potassco's encodings.
% Optional input: claimed_obj(I), claimed_action(K, P, A, I), claimed_attr(I, A),
% claimed_rel(I, R, J) and claimed_displacement(K, Millimetres) widen the domains with what a candidate
% plan mentions, so that the candidate itself is a point of the space.
% =============================================================================

% -----------------------------------------------------------------------------
% Domains
% -----------------------------------------------------------------------------
step(1..max_actions).
step(K) :- claimed_action(K, _, _, _).
plan_obj(I) :- known(I).
plan_obj(I) :- claimed_obj(I).
% Evidence is drawn from the FACTs and from what the candidate claims: an
% evidence item outside both can never be part of a valid plan (verify/fact.lp),
% so leaving it out of the domain only bounds the search.
% Search bounds. Each one leaves out only arguments that an error-severity check
% of verify/*.lp rejects in every plan, and each is keyed to that check's
% severity: turn the check into a warning (or drop it) with --rules and the
% bound is lifted with it, so the verifier stays the one definition of validity.
search_bound(target_class) :- violation_kind(target_wrong_class, _, error, _).
search_bound(push_occluder) :- violation_kind(push_not_occluder, _, error, _).
% Targets are drawn from the classes some task acts on (task_target_class/2 of
% domain.lp), plus whatever the candidate claims: any other target breaks
% target_wrong_class.
target_choice(I) :- obj(I, C), task_target_class(_, C), search_bound(target_class).
target_choice(I) :- plan_obj(I), not search_bound(target_class).
target_choice(I) :- claimed_obj(I).
% Each primitive is drawn with the arm domain.lp assigns it (primitive_arm/2); an
% approach over the possible targets; a push over the objects that occlude some
% object (occluder/2 of domain.lp: a push on anything else breaks
% push_not_occluder); plus whatever the candidate claims.
action_choice(approach, A, I) :- primitive_arm(approach, A), target_choice(I).
pushable(I) :- occluder(_, I), search_bound(push_occluder).
pushable(I) :- plan_obj(I), not search_bound(push_occluder).
action_choice(push, A, I) :- primitive_arm(push, A), pushable(I).
action_choice(P, A, I) :- primitive_arm(P, A), P != approach, P != push, plan_obj(I).
action_choice(P, A, I) :- claimed_action(_, P, A, I).
ev_attr(I, A) :- attr(I, A).
ev_attr(I, A) :- claimed_attr(I, A).
ev_rel(I, R, J) :- rel(I, R, J).
ev_rel(I, R, J) :- claimed_rel(I, R, J).

% -----------------------------------------------------------------------------
% Generate
% -----------------------------------------------------------------------------
1 { cand_task(T) : vocab(task, T) } 1.
{ cand_target(I) : target_choice(I) } 1.
1 { cand_coop(0) ; cand_coop(1) } 1.
{ cand_action(K, P, A, I) : action_choice(P, A, I) } 1 :- step(K).
% Steps are numbered 1..N without gaps.
:- action_at(K), K > 1, not action_at(K - 1).
{ cand_evidence_attr(I, A) : ev_attr(I, A) }.
{ cand_evidence_rel(I, R, J) : ev_rel(I, R, J) }.
{ cand_displacement(K, D) : claimed_displacement(K, D) } 1 :- step(K).
cand_no_target :- not cand_target(_).
% How many actions the plan has (a claim of its own: "the sequence ends here").
plan_length(N) :- N = #count { K : action_at(K) }.

% -----------------------------------------------------------------------------
% Test: the verifier's errors are hard constraints
% -----------------------------------------------------------------------------
error_code(C) :- violation_kind(C, _, error, _).
% (relax.lp turns this into a soft constraint, to find the unavoidable violations)
:- violation(C, _, _, _), error_code(C), not relaxed.

#show default_push_mm/1.
#show cand_task/1.
#show cand_target/1.
#show cand_coop/1.
#show cand_action/4.
#show cand_evidence_attr/2.
#show cand_evidence_rel/3.
