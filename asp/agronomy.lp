% =============================================================================
% agronomy.lp -- what the crop asks for: the candidate sets of Algorithm 1
% (ripe fruit, leaves, unripe fruit), dense unripe clusters, and which tasks
% the scene warrants. Shared by the rule baseline and the solver planner.
% =============================================================================

% -----------------------------------------------------------------------------
% Constants
% -----------------------------------------------------------------------------
% delta_leaf: prune when at least this many leaves are seen (Alg. 1 line 6).
#const delta_leaf = 3.
% sheet_leaf_min: the rule sheet (Section 4.2, asp/reference.lp) labels pruning only
% under heavy foliage, at least this many leaves; the paper gives neither number. The
% solver planner ranks pruning before thinning only then (planner.lp); Algorithm 1
% (baseline.lp) uses delta_leaf alone.
#const sheet_leaf_min = 5.
% cluster_min: a dense unripe cluster has at least this many unripe fruits
% connected through near (either direction) (Alg. 1 line 8).
#const cluster_min = 3.

% -----------------------------------------------------------------------------
% The candidate sets of Alg. 1 lines 1-3
% -----------------------------------------------------------------------------
ripe_fruit(I) :- obj(I, fruit), attr(I, ripe).
unripe_fruit(I) :- obj(I, fruit), attr(I, unripe).
leaf(I) :- obj(I, leaf).
n_ripe(N) :- N = #count { I : ripe_fruit(I) }.
n_leaf(N) :- N = #count { I : leaf(I) }.

% -----------------------------------------------------------------------------
% EXISTS DENSE UNRIPE CLUSTER: connected components of unripe fruits under near
% -----------------------------------------------------------------------------
linked(I, J) :- unripe_fruit(I), unripe_fruit(J), rel(I, near, J).
linked(J, I) :- linked(I, J).
reach(I, I) :- unripe_fruit(I).
reach(I, K) :- reach(I, J), linked(J, K).
% A cluster is named by its lowest member id.
cluster_of(I, R) :- unripe_fruit(I), R = #min { J : reach(I, J) }.
cluster_size(R, N) :- cluster_of(_, R), N = #count { I : cluster_of(I, R) }.
dense(R) :- cluster_size(R, N), N >= cluster_min.

% -----------------------------------------------------------------------------
% Which tasks the scene warrants (the conditions of Alg. 1 lines 4, 6 and 8)
% warrant(Task, Counted, Constant, Need, Have): Task is warranted when this scene has
% Have >= Need of what Counted names ('agrilogic why' prints the numbers; Constant is the
% #const that sets Need, "" when none does).
% -----------------------------------------------------------------------------
% Harvest: at least one ripe fruit.
warrant(harvest, "ripe fruits", "", 1, N) :- n_ripe(N).
% Prune: at least delta_leaf leaves (and at least one).
warrant(prune, "leaves", "delta_leaf", M, L) :- n_leaf(L), M = #max { delta_leaf; 1 }.
% Thin: a cluster of at least cluster_min unripe fruits linked through near (and at least one).
warrant(thin, "unripe fruits linked through near in one cluster", "cluster_min", M, C) :-
    M = #max { cluster_min; 1 }, C = #max { 0; N : cluster_size(_, N) }.
warranted(T) :- warrant(T, _, _, Need, Have), Have >= Need.
% An unripe fruit in a dense cluster.
in_dense(I) :- cluster_of(I, R), dense(R).
% Heavy foliage in the rule sheet's sense.
heavy_foliage :- n_leaf(L), L >= sheet_leaf_min.
% The size of the largest dense cluster, and the size of each fruit's cluster.
max_dense_size(M) :- dense(_), M = #max { N : cluster_size(R, N), dense(R) }.
cluster_size_of(I, N) :- cluster_of(I, R), cluster_size(R, N).
% How many fruits a leaf occludes.
occludes_fruits(I, N) :- leaf(I), N = #count { F : obj(F, fruit), occluder(F, I) }.

#show warranted/1.
