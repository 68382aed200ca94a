% =============================================================================
% domain.lp -- what the tasks and primitives mean, shared by every program
% (the verifier, the rule baseline and the solver planner).
%
% Inputs:  the FACTs  obj/2, attr/2, rel/3, score/2, box/5, rel_score/4
%          and the vocabulary  vocab(Kind, Token)  written from ontology/*.yaml.
% =============================================================================

% -----------------------------------------------------------------------------
% Constants (override with -c NAME=VALUE)
% -----------------------------------------------------------------------------
% Longest admissible primitive sequence (CAS bound on plan length).
#const max_actions = 6.
% Default push displacement alpha of Eq. (28), in millimetres (0.08 m).
#const push_displacement_mm = 80.
default_push_mm(push_displacement_mm).
% Admissible push displacement range, in millimetres.
#const min_push_mm = 10.
#const max_push_mm = 200.
% How many pushes one object may get in one plan. 1 is the paper's single-shot plan; the
% closed loop (campaign --loop closed) re-pushes a leaf that the look after a push found still
% in the way and verifies each revision with this set to its --max-pushes.
#const max_pushes_per_object = 1.

% -----------------------------------------------------------------------------
% Task semantics (paper Section 3.3: harvest ripe fruit, thin unripe fruit,
% prune leaves; idle does nothing)
% -----------------------------------------------------------------------------
% The class the target of each task must have.
task_target_class(harvest, fruit).
task_target_class(thin, fruit).
task_target_class(prune, leaf).
% The attribute the target of each task must carry.
task_target_attr(harvest, ripe).
task_target_attr(thin, unripe).
% Tasks that act on a target.
acting_task(T) :- task_target_class(T, _).

% -----------------------------------------------------------------------------
% Primitive semantics (Eq. 23): the primary arm approaches, the secondary pushes
% -----------------------------------------------------------------------------
primitive_arm(approach, primary).
primitive_arm(push, secondary).

% -----------------------------------------------------------------------------
% Derived scene notions
% -----------------------------------------------------------------------------
% An object id is known when the FACT set has an object fact for it.
known(I) :- obj(I, _).
% J occludes I: the subject-centric <I, occluded, J> (J is the occluder).
occluder(I, J) :- rel(I, occluded, J).
% J is a flexible occluder of I: the secondary arm can push it aside, and must
% before the primary arm approaches I (Eq. 31: cooperation).
flexible_occluder(I, J) :- occluder(I, J), attr(J, flexible).
% Box area in square pixels.
area(I, (X2 - X1) * (Y2 - Y1)) :- box(I, X1, Y1, X2, Y2).
