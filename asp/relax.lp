% =============================================================================
% relax.lp -- the verifier's errors as soft constraints: the answer with the
% fewest error violations shows which checks cannot be avoided under the
% given assumptions (used by 'explain --minimal' and 'why').
% =============================================================================
% Set true by the caller (an external, so one grounding serves both the hard
% and the soft reading).
#external relaxed.
#minimize { 1@100, C, S, O, D : violation(C, S, O, D), error_code(C), relaxed }.
% The planner's exclusions (planner.lp), when it is part of the program.
#minimize { 1@99, X : excluded(X), relaxed }.
#show excluded/1.
#show violation/4.
