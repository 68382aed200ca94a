% =============================================================================
% confidence.lp -- confidence-aware FACTs (the paper's future work). Off by
% default; on with --confidence conservative|reobserve.
%
% A relation that decides cooperation (a critical predicate) whose score is
% below the confidence band is uncertain. The decision rests on an uncertain
% FACT when it concerns the plan's target.
% =============================================================================

% -----------------------------------------------------------------------------
% Constants
% -----------------------------------------------------------------------------
% Confidence band in permille: a critical relation scored below it is uncertain.
#const confidence_band = 500.

% -----------------------------------------------------------------------------
% Define
% -----------------------------------------------------------------------------
% occluded decides cooperation (Eq. 31), so its FACTs are critical.
critical(occluded).
uncertain(rel(I, R, J)) :- rel_score(I, R, J, S), critical(R), S < confidence_band.
% The plan's decision rests on an uncertain occlusion of its target.
reobserve(rel(T, occluded, J)) :- cand_target(T), uncertain(rel(T, occluded, J)).

% -----------------------------------------------------------------------------
% Conservative planning (read only when this file is part of the planner)
% -----------------------------------------------------------------------------
preference(45, "conservative: the decision rests on no uncertain critical FACT").
#minimize { 1@45, F : reobserve(F) }.

#show uncertain/1.
#show reobserve/1.
