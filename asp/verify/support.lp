% =============================================================================
% verify/support.lp -- the FACTs each claim of a plan rests on, for explanations.
% support(Claim, Fact): Claim is target, step(K) or evidence.
% =============================================================================

% The target's class and the attribute the task needs.
support(target, obj(T, C)) :- cand_target(T), obj(T, C).
support(target, attr(T, A)) :- cand_task(K), task_target_attr(K, A), cand_target(T), attr(T, A).
% A push rests on the occlusion of the target and the occluder's flexibility.
support(step(K), rel(T, occluded, J)) :- cand_action(K, push, _, J), cand_target(T), occluder(T, J).
support(step(K), attr(J, flexible)) :- cand_action(K, push, _, J), attr(J, flexible).
% An approach rests on the target's object fact.
support(step(K), obj(T, C)) :- cand_action(K, approach, _, T), cand_target(T), obj(T, C).
% Evidence the plan cites and the FACT set holds.
support(evidence, attr(I, A)) :- cand_evidence_attr(I, A), attr(I, A).
support(evidence, rel(I, R, J)) :- cand_evidence_rel(I, R, J), rel(I, R, J).
