% =============================================================================
% fix.lp -- the nearest valid plan to a candidate: the valid plan (generate.lp
% + verify/*.lp) with the smallest weighted edit from the candidate's claims.
%
% Input, written from the candidate:  orig_task(T)  orig_target(I) | orig_no_target
%   orig_coop(C)  orig_action(K, P, A, I)  orig_displacement(K, D)
%   orig_evidence_attr(I, A)  orig_evidence_rel(I, R, J)
% =============================================================================

% -----------------------------------------------------------------------------
% Edit weights (task > target > cooperation > action > displacement, evidence)
% -----------------------------------------------------------------------------
% Changing the task.
#const w_task = 16.
% Changing the target.
#const w_target = 8.
% Flipping cooperation.
#const w_coop = 4.
% Each action step that is changed, added or removed.
#const w_action = 2.
% Each displacement or evidence item that is changed, added or removed.
#const w_minor = 1.

% -----------------------------------------------------------------------------
% Define: what differs from the candidate
% -----------------------------------------------------------------------------
changed(task, w_task) :- orig_task(T), not cand_task(T).
changed(target, w_target) :- orig_target(I), not cand_target(I).
changed(target, w_target) :- orig_no_target, cand_target(_).
changed(coop, w_coop) :- orig_coop(C), not cand_coop(C).
changed(action(K), w_action) :- orig_action(K, P, A, I), not cand_action(K, P, A, I).
changed(action(K), w_action) :- cand_action(K, P, A, I), not orig_action(K, P, A, I).
changed(displacement(K), w_minor) :- orig_displacement(K, D), pushed_at(K, _), not cand_displacement(K, D).
changed(evidence_attr(I, A), w_minor) :- orig_evidence_attr(I, A), not cand_evidence_attr(I, A).
changed(evidence_attr(I, A), w_minor) :- cand_evidence_attr(I, A), not orig_evidence_attr(I, A).
changed(evidence_rel(I, R, J), w_minor) :- orig_evidence_rel(I, R, J), not cand_evidence_rel(I, R, J).
changed(evidence_rel(I, R, J), w_minor) :- cand_evidence_rel(I, R, J), not orig_evidence_rel(I, R, J).

% -----------------------------------------------------------------------------
% Optimise: the smallest weighted edit, then the lowest target id (determinism)
% -----------------------------------------------------------------------------
#minimize { W@2, X : changed(X, W) }.
#minimize { I@1 : cand_target(I) }.

#show cand_displacement/2.
