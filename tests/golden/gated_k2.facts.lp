% FACTs of scene gated: 4 objects, 2 relations
obj(3,leaf).
attr(3,flexible).
score(3,800).
box(3,90,190,180,240).
obj(5,pedicel).
attr(5,rigid).
score(5,600).
box(5,120,180,130,202).
obj(7,fruit).
attr(7,rigid).
attr(7,unripe).
attr(7,yellow).
score(7,900).
box(7,100,201,150,252).
obj(9,fruit).
attr(9,rigid).
attr(9,ripe).
score(9,500).
box(9,300,200,340,240).
rel(7,attached_to,5).
rel_score(7,attached_to,5,900).
rel(7,occluded,3).
rel_score(7,occluded,3,700).
% gate dropped object (12,): below_tau_det
% gate dropped relation (12, 'occluded', 9): dangling
% gate dropped relation (9, 'near', 7): over_k_rel
% gate dropped relation (7, 'near', 3): pair_duplicate
