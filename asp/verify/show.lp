% =============================================================================
% verify/show.lp -- what the verifier reads back.
% =============================================================================
#show violation/4.
#show violation_kind/4.
#show support/2.
