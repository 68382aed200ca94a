% =============================================================================
% relax.lp -- the verifier's errors as soft constraints: the answer with the
% fewest error violations shows which checks cannot be avoided under the
% given assumptions (used by 'explain --minimal' and 'why').
% =============================================================================
relaxed.
#minimize { 1@100, C, S, O, D : violation(C, S, O, D), error_code(C) }.
% The planner's exclusions (planner.lp), when it is part of the program.
#minimize { 1@99, X : excluded(X) }.
#show excluded/1.
#show violation/4.
