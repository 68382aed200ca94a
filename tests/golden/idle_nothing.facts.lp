% FACTs of scene idle-nothing: 3 objects, 1 relations
obj(1,fruit).
attr(1,green).
attr(1,rigid).
attr(1,unripe).
score(1,900).
box(1,400,300,450,350).
obj(2,leaf).
attr(2,flexible).
score(2,800).
box(2,100,100,200,200).
obj(3,stem).
attr(3,rigid).
score(3,950).
box(3,600,0,630,720).
rel(1,attached_to,3).
rel_score(1,attached_to,3,500).
