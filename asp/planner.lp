% =============================================================================
% planner.lp -- the solver planner (--planner asp): among the valid plans of
% generate.lp, the one agronomy and effort prefer. Every preference is one
% #minimize statement with a priority (higher @ is more important) and a
% preference/2 fact naming it, so 'agrilogic why' can say which one ruled a
% decision out. Edit the weights or priorities here, or override this file
% with --rules.
% =============================================================================

% -----------------------------------------------------------------------------
% Hard: act when the scene warrants it (agronomy.lp), idle only when nothing is.
% Each exclusion is one excluded/1 atom, so 'why' can name it; relax.lp makes
% them soft.
% -----------------------------------------------------------------------------
% An acting task is chosen only when the scene warrants it.
excluded(not_warranted(T)) :- cand_task(T), acting_task(T), not warranted(T).
% Idle is chosen only when no task is warranted.
excluded(idle_while_warranted(T)) :- cand_task(idle), warranted(T).
:- excluded(_), not relaxed.

% -----------------------------------------------------------------------------
% Preferences, most important first
% -----------------------------------------------------------------------------
% Task priority: harvest before prune before thin; as in the rule sheet (Section 4.2,
% asp/reference.lp), pruning comes before thinning only under heavy foliage
% (agronomy.lp: sheet_leaf_min leaves), else thinning comes first.
task_rank(harvest, 0).
task_rank(prune, 1) :- heavy_foliage.
task_rank(thin, 2) :- heavy_foliage.
task_rank(thin, 1) :- not heavy_foliage.
task_rank(prune, 2) :- not heavy_foliage.
task_rank(idle, 3).
preference(60, "task priority: harvest before prune before thin (thin before prune without heavy foliage)").
#minimize { R@60 : cand_task(T), task_rank(T, R) }.

% A thinning target lies in a dense unripe cluster.
preference(50, "a thinning target lies in a dense unripe cluster").
#minimize { 1@50 : cand_task(thin), cand_target(I), not in_dense(I) }.

% The reference rule sheet's decisions (Section 4.2, asp/reference.lp ranks them the
% same way) come before effort and warnings, so the planner agrees with the sheet
% whenever that decision is valid and feasible; an infeasible one is forbidden by the
% re-plan loop (below) and the next one in this order is taken.
% Thinning: the largest dense cluster first ...
preference(44, "thin in the largest dense cluster (the rule sheet's thinning decision)").
#minimize { M - N@44 : cand_task(thin), cand_target(I), cluster_size_of(I, N), max_dense_size(M) }.
% ... and in it the smallest box.
preference(43, "thin the smallest fruit box of its cluster (the rule sheet's thinning decision)").
#minimize { A@43 : cand_task(thin), cand_target(I), in_dense(I), area(I, A) }.
% Pruning: the leaf that occludes the most fruits.
preference(42, "prune the leaf that occludes the most fruits (the rule sheet's pruning decision)").
#minimize { -N@42 : cand_task(prune), cand_target(I), occludes_fruits(I, N) }.
% ... then the largest leaf box.
preference(41, "prune the largest leaf box (the rule sheet's tie-break)").
#minimize { -A@41 : cand_task(prune), cand_target(I), area(I, A) }.

% Every verifier warning costs (rigid occluder on the approach line,
% a flexible occluder left in place).
preference(40, "no verifier warning (no rigid occluder on the approach line, no occluding leaf left in place)").
#minimize { 1@40, C, S, O, D : violation(C, S, O, D), violation_kind(C, _, warning, _) }.

% Effort: fewest pushes.
preference(30, "effort: fewest pushes").
#minimize { 1@30, K : cand_action(K, push, _, _) }.

% Detection confidence of the target (score in permille).
preference(10, "higher detection confidence of the target").
#minimize { 1000 - S@10 : cand_target(I), score(I, S) }.

% Determinism: lowest target id, then pushes in increasing id order.
preference(0, "tie-breaks: lowest target id, pushes in increasing id order").
#minimize { I@0 : cand_target(I) }.
% (maximising the sum of step * id over pushes sorts them by increasing id)
#minimize { -K * J@0, K : cand_action(K, push, _, J) }.

% Every preference level is present in the cost vector, even with nothing to pay.
#minimize { 0@L, level : preference(L, _) }.

% -----------------------------------------------------------------------------
% Evidence: the plan cites exactly the FACTs its decision rests on
% (support/2 of verify/support.lp, other than the evidence itself)
% -----------------------------------------------------------------------------
plan_support(F) :- support(C, F), C != evidence.
:- cand_evidence_attr(I, A), not plan_support(attr(I, A)).
:- cand_evidence_rel(I, R, J), not plan_support(rel(I, R, J)).
:- plan_support(attr(I, A)), not cand_evidence_attr(I, A).
:- plan_support(rel(I, R, J)), not cand_evidence_rel(I, R, J).

#show preference/2.

% -----------------------------------------------------------------------------
% Feasibility in the loop: a primitive the motion gate reported infeasible for
% this target is not planned again. The re-plan loop grounds one part per report.
% -----------------------------------------------------------------------------
#program infeasible(p, a, i, t).
% The primitive p by arm a on object i is infeasible when the target is t.
excluded(infeasible(p, a, i, t)) :- cand_action(_, p, a, i), cand_target(t).
:- excluded(infeasible(p, a, i, t)), not relaxed.
