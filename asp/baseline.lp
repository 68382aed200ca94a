% =============================================================================
% baseline.lp -- Algorithm 1 of the paper (rule-based task-and-cooperation
% decision, Park and Son 2025), plus the deterministic choice of ONE target
% that an executable plan needs.
%
% Reads the FACTs, domain.lp and agronomy.lp. Writes:
%   alg_task(T)       the task tau_t                       (Alg. 1 lines 4-11)
%   vstar(I)          the target set V*_t                  (Alg. 1 lines 5, 7, 9)
%   v_occ(J) v_rig(J) v_flex(J), alg_coop                  (Alg. 1 lines 12-15, Eq. 31)
%   chosen(I)         the one target of the plan (tie-break below)
%   plan_push(J)      one push per flexible occluder of the chosen target
%   plan_evidence_attr(I, A), plan_evidence_rel(I, R, J)
% =============================================================================

% -----------------------------------------------------------------------------
% Alg. 1 lines 4-11: the task and the target set V*
% -----------------------------------------------------------------------------
alg_task(harvest) :- warranted(harvest).
alg_task(prune) :- not warranted(harvest), warranted(prune).
alg_task(thin) :- not warranted(harvest), not warranted(prune), warranted(thin).
alg_task(idle) :- not alg_task(harvest), not alg_task(prune), not alg_task(thin).

vstar(I) :- alg_task(harvest), ripe_fruit(I).
vstar(I) :- alg_task(prune), leaf(I).
% SELECT THIN TARGETS: every unripe fruit of a dense cluster.
vstar(I) :- alg_task(thin), in_dense(I).

% -----------------------------------------------------------------------------
% Alg. 1 lines 12-15 / Eq. (31): occluder sets over V* and the cooperation flag
% -----------------------------------------------------------------------------
v_occ(J) :- vstar(I), occluder(I, J).
v_rig(J) :- v_occ(J), attr(J, rigid).
v_flex(J) :- v_occ(J), attr(J, flexible).
alg_coop :- v_flex(_).

% -----------------------------------------------------------------------------
% Tie-break: the one target of the executable plan. Each candidate gets a key
% (K1, K2, K3); the lowest key wins, compared left to right, then the lowest id.
%   harvest: (has a rigid occluder 0/1, number of occluders, -score)
%   prune:   (-number of fruits it occludes, -box area, 0)
%   thin:    candidates = the largest dense cluster (ties: lowest cluster id);
%            key (box area, 0, 0): the smallest box
% -----------------------------------------------------------------------------
rigid_blocked(I) :- vstar(I), occluder(I, J), attr(J, rigid).
n_occ(I, N) :- vstar(I), N = #count { J : occluder(I, J) }.
key(I, 1, N, -S) :- alg_task(harvest), vstar(I), n_occ(I, N), score(I, S), rigid_blocked(I).
key(I, 0, N, -S) :- alg_task(harvest), vstar(I), n_occ(I, N), score(I, S), not rigid_blocked(I).

key(I, -N, -A, 0) :- alg_task(prune), vstar(I), occludes_fruits(I, N), area(I, A).

max_cluster(M) :- alg_task(thin), M = #max { N : cluster_size(R, N), dense(R) }.
thin_cluster(R) :- max_cluster(M), R = #min { R0 : cluster_size(R0, M), dense(R0) }.
key(I, A, 0, 0) :- alg_task(thin), thin_cluster(R), cluster_of(I, R), area(I, A).

best1(M) :- key(_, _, _, _), M = #min { K : key(_, K, _, _) }.
stage1(I) :- key(I, K, _, _), best1(K).
best2(M) :- stage1(_), M = #min { K : stage1(I), key(I, _, K, _) }.
stage2(I) :- stage1(I), key(I, _, K, _), best2(K).
best3(M) :- stage2(_), M = #min { K : stage2(I), key(I, _, _, K) }.
stage3(I) :- stage2(I), key(I, _, _, K), best3(K).
chosen(I) :- stage3(I), I = #min { J : stage3(J) }.

% -----------------------------------------------------------------------------
% The executable plan: one push (secondary arm) per flexible occluder of the
% chosen target, then one approach (primary arm) on it.
% -----------------------------------------------------------------------------
% (at most max_actions - 1 pushes, lowest ids first, so the plan stays within
% the CAS length bound; any further occluder is left in place and the verifier warns)
flex_occluder(J) :- chosen(T), flexible_occluder(T, J).
push_rank(J, R) :- flex_occluder(J), R = #count { J0 : flex_occluder(J0), J0 <= J }.
plan_push(J) :- push_rank(J, R), R < max_actions.
plan_evidence_attr(T, A) :- chosen(T), alg_task(K), task_target_attr(K, A).
plan_evidence_attr(J, flexible) :- plan_push(J).
plan_evidence_rel(T, occluded, J) :- chosen(T), plan_push(J).

#show alg_task/1.
#show vstar/1.
#show v_rig/1.
#show v_flex/1.
#show alg_coop/0.
#show chosen/1.
#show plan_push/1.
#show plan_evidence_attr/2.
#show plan_evidence_rel/3.
% The push displacement of Eq. (28) the plan uses, in millimetres (domain.lp).
#show default_push_mm/1.
