% =============================================================================
% reference.lp -- the rule sheet that labels each simulated trial (Section 4.2):
% the reference task, its candidate targets ranked best first, and the
% cooperation flag of each candidate (Eq. 31). Solved with clingo together
% with agronomy.lp, whose constants it shares (cluster_min); the simulator
% (agrilogic/sim/labels.py) writes the ground-truth inputs below and then picks,
% in rank order, the first candidate whose reference plan passes the motion
% gate ("immediate feasibility constraints", Section 4.2).
%
% Inputs (ground truth of the simulated scene, integers):
%   sheet_obj(I, Class)        every visible object
%   sheet_rigidity(I, R)       R = rigid | flexible (Eq. 17, from the ontology)
%   sheet_ripe(I)              a red fruit (Eq. 16)
%   sheet_visible(I, P)        visible fraction, in 1/10000
%   sheet_depth(I, Um)         depth at the box centre, micrometres
%   sheet_occluded(I, J)       <I occluded J>: J hides >= 10 % of I
%   sheet_hides(J, F, P)       J hides this share of fruit F's mask, in 1/10000
%   sheet_radius(I, Um)        a fruit's true radius, micrometres
%   sheet_area(I, A)           the box area in square pixels (as box/5 gives it)
%   sheet_near(I, J)           <I near J>: surfaces within 0.04 m (both ways)
%   sheet_gap(I, J, Um)        true surface gap between two unripe fruits, micrometres
%   sheet_access(I, N, L)      the approach alone to fruit I, on the canopy as drawn: of N
%                              access rays from its approach pose, L meet a leaf first
%                              (agrilogic/sim/approach_access.py: geometry, not a rule)
%   sheet_access_tested        the ray test was run (absent: cooperation by occlusion alone)
% Output: sheet_task/1, sheet_rule/2, sheet_rank(I, R) (1 = best), sheet_coop/1,
%   sheet_coop_occlusion/1 (the occlusion-only reading of cooperation, as before the
%   access reading), sheet_occluder(I, J, R) (candidate I is occluded by J of rigidity R).
% =============================================================================

% -----------------------------------------------------------------------------
% Constants. The sheet and Algorithm 1 differ where the paper does:
% Algorithm 1 (Section 3.5.1, line 6) prunes when it sees at least delta_leaf
% leaves (agronomy.lp); the rule sheet (Section 4.2) labels pruning "when foliage
% removal was necessary to improve safe access or reduce obstruction", which
% the sheet models as heavy foliage: at least sheet_leaf_min visible leaves.
% The paper gives neither number. Algorithm 1's dense cluster uses the near
% relation (agronomy.lp); the sheet uses the true surface gap (sheet_gap_um).
% The cluster size, cluster_min, is one constant (agronomy.lp).
% -----------------------------------------------------------------------------
% (sheet_leaf_min, the heavy-foliage threshold, is defined in agronomy.lp next to
% delta_leaf: the solver planner ranks pruning by it too.)
% Unripe fruits form a cluster when their surfaces are this close, micrometres.
#const sheet_gap_um = 10000.
% A candidate target must show at least this share of its mask, in 1/10000.
#const sheet_min_visible = 500.

% -----------------------------------------------------------------------------
% Define: the candidate sets
% -----------------------------------------------------------------------------
seen(I) :- sheet_visible(I, P), P >= sheet_min_visible.
s_fruit(I) :- sheet_obj(I, fruit), seen(I).
s_ripe(I) :- s_fruit(I), sheet_ripe(I).
s_unripe(I) :- s_fruit(I), not sheet_ripe(I).
s_leaf(I) :- sheet_obj(I, leaf).
s_n_leaf(N) :- N = #count { I : s_leaf(I) }.
rigid_occ(I) :- sheet_occluded(I, J), sheet_rigidity(J, rigid).
flex_occ(I) :- sheet_occluded(I, J), sheet_rigidity(J, flexible).
b(I, 1) :- rigid_occ(I).
b(I, 0) :- sheet_obj(I, _), not rigid_occ(I).
f(I, 1) :- flex_occ(I).
f(I, 0) :- sheet_obj(I, _), not flex_occ(I).

% Dense unripe clusters: connected components under gap <= sheet_gap_um.
s_link(I, J) :- sheet_gap(I, J, G), G <= sheet_gap_um, s_unripe(I), s_unripe(J).
s_link(J, I) :- s_link(I, J).
s_reach(I, I) :- s_unripe(I).
s_reach(I, K) :- s_reach(I, J), s_link(J, K).
s_cluster(I, R) :- s_unripe(I), R = #min { J : s_reach(I, J) }.
s_size(R, N) :- s_cluster(_, R), N = #count { I : s_cluster(I, R) }.
s_dense(R) :- s_size(R, N), N >= cluster_min.
% Mean depth of a cluster (micrometres, rounded down): the nearer one first on ties.
s_mean_depth(R, S / N) :- s_dense(R), s_size(R, N),
    S = #sum { D, I : s_cluster(I, R), sheet_depth(I, D) }.

% -----------------------------------------------------------------------------
% The task: the first rule that fires (R1 harvest, R2 prune, R3 thin, R4 idle)
% -----------------------------------------------------------------------------
sheet_task(harvest) :- s_ripe(_).
sheet_task(prune) :- not sheet_task(harvest), s_n_leaf(N), N >= sheet_leaf_min.
sheet_task(thin) :- not sheet_task(harvest), not sheet_task(prune), s_dense(_).
sheet_task(idle) :- not sheet_task(harvest), not sheet_task(prune), not sheet_task(thin).
sheet_rule(harvest, N) :- sheet_task(harvest), N = #count { I : s_ripe(I) }.
sheet_rule(prune, N) :- sheet_task(prune), s_n_leaf(N).
sheet_rule(thin, N) :- sheet_task(thin), N = #max { M : s_size(R, M), s_dense(R) }.
sheet_rule(idle, 0) :- sheet_task(idle).

% -----------------------------------------------------------------------------
% Candidate keys: the smaller tuple is the better reference target
% -----------------------------------------------------------------------------
% R1: not occluded by a rigid organ, then not by a leaf, then nearest, then lowest id.
key(I, (B, F, D, I)) :- sheet_task(harvest), s_ripe(I), b(I, B), f(I, F), sheet_depth(I, D).
% R2: the leaf occluding the most fruits, then the largest box, then nearest, then
% lowest id (the keys of Algorithm 1's tie-break, baseline.lp).
n_hidden(L, N) :- s_leaf(L), N = #count { F : sheet_occluded(F, L), sheet_obj(F, fruit) }.
key(I, (-N, -A, D, I)) :- sheet_task(prune), n_hidden(I, N), sheet_area(I, A),
    sheet_depth(I, D).
% R3: the task fires on a true-gap dense cluster (above); the target is chosen in the
% locally dense context the robot sees: the unripe fruits grouped by the near relation,
% the largest such group of at least cluster_min fruits first, in it the smallest box,
% then the smallest true radius, then lowest id (Algorithm 1's SELECT THIN TARGETS and
% tie-break, baseline.lp).
n_link(I, J) :- sheet_near(I, J), s_unripe(I), s_unripe(J).
n_link(J, I) :- n_link(I, J).
n_reach(I, I) :- s_unripe(I).
n_reach(I, K) :- n_reach(I, J), n_link(J, K).
n_group(I, R) :- s_unripe(I), R = #min { J : n_reach(I, J) }.
n_size(R, N) :- n_group(_, R), N = #count { I : n_group(I, R) }.
key(I, (-N, A, U, I)) :- sheet_task(thin), n_group(I, R), n_size(R, N), N >= cluster_min,
    sheet_area(I, A), sheet_radius(I, U).
% (no near group is dense: the true-gap clusters' fruits, largest and nearest first)
near_dense :- n_size(_, N), N >= cluster_min.
key(I, (-N, M, R, A, I)) :- sheet_task(thin), not near_dense, s_cluster(I, R), s_dense(R),
    s_size(R, N), s_mean_depth(R, M), sheet_area(I, A).

% -----------------------------------------------------------------------------
% Display: the rank of each candidate and whether it calls for cooperation (Eq. 31)
% -----------------------------------------------------------------------------
sheet_rank(I, R + 1) :- key(I, K), R = #count { J : key(J, L), L < K }.
% Occlusion reading (labels before the access reading): a leaf occludes the candidate.
sheet_coop_occlusion(I) :- key(I, _), flex_occ(I).
% Access reading: a leaf occludes it and the approach alone does not give access. Check: the
% approach alone has access when it cast rays and none met a leaf first.
approach_clear(I) :- sheet_access(I, N, 0), N > 0.
% Check: a tested fruit without a clear approach needs the push (a leaf target is reached,
% not looked at: it has no sheet_access and keeps the occlusion reading).
sheet_coop(I) :- sheet_coop_occlusion(I), sheet_access_tested, not approach_clear(I).
sheet_coop(I) :- sheet_coop_occlusion(I), not sheet_access_tested.
% Each candidate's occluders with their rigidity: the reference plan pushes the flexible ones.
sheet_occluder(I, J, R) :- key(I, _), sheet_occluded(I, J), sheet_rigidity(J, R).

% The thresholds in force (for the label record).
sheet_const("sheet_leaf_min", sheet_leaf_min).
sheet_const("cluster_min", cluster_min).
sheet_const("sheet_gap_um", sheet_gap_um).
sheet_const("sheet_min_visible", sheet_min_visible).

#show sheet_task/1.
#show sheet_const/2.
#show sheet_rule/2.
#show sheet_rank/2.
#show sheet_coop/1.
#show sheet_coop_occlusion/1.
#show sheet_occluder/3.
