% =============================================================================
% verify/fact.lp -- C_fact: every object, attribute and relation the plan
% references must be a FACT (Eq. 22). Any violation here is a hallucination.
%
% Candidate atoms (written from the plan):
%   cand_task(T)  cand_target(I)  cand_coop(0|1)  cand_action(K, Prim, Arm, I)
%   cand_displacement(K, Millimetres)  cand_evidence_attr(I, A)  cand_evidence_rel(I, R, J)
% Voice: violation(Code, Step, Object, Detail); Step 0 = the whole plan. In a
% Detail term the constant `target` stands for the plan's target id (the
% verifier writes the id in), which keeps the checks linear in the scene size.
% violation_kind(Code, Category, Severity, Template) documents each code.
% =============================================================================

% -----------------------------------------------------------------------------
% Referenced objects
% -----------------------------------------------------------------------------
% The target id must be an object of this scene.
violation(unknown_target, 0, T, obj(T)) :- cand_target(T), not known(T).
violation_kind(unknown_target, fact, error,
    "target_id {object} is not an object in the FACT set; choose one of the listed obj(...) ids").

% Every action must act on an object of this scene.
violation(unknown_action_object, K, I, obj(I)) :- cand_action(K, _, _, I), not known(I).
violation_kind(unknown_action_object, fact, error,
    "step {step}: object_id {object} is not an object in the FACT set; use an id listed in obj(...)").

% -----------------------------------------------------------------------------
% Evidence: attributes
% -----------------------------------------------------------------------------
% The objects the evidence cites.
evidence_obj(I) :- cand_evidence_attr(I, _).
evidence_obj(I) :- cand_evidence_rel(I, _, _).
evidence_obj(J) :- cand_evidence_rel(_, _, J).
% Evidence must cite objects of this scene only.
violation(evidence_unknown_object, 0, I, obj(I)) :- evidence_obj(I), not known(I).
violation_kind(evidence_unknown_object, fact, error,
    "evidence cites object {object}, which is not in the FACT set; remove it").

% An evidence attribute token must be in the ontology's attribute vocabulary.
violation(evidence_unknown_attribute, 0, I, A) :- cand_evidence_attr(I, A), not vocab(attribute, A).
violation_kind(evidence_unknown_attribute, fact, error,
    "evidence attribute {detail} of object {object} is not an attribute token of the ontology").

% An evidence attribute must be a FACT.
violation(evidence_attr_not_fact, 0, I, attr(I, A)) :-
    cand_evidence_attr(I, A), known(I), vocab(attribute, A), not attr(I, A).
violation_kind(evidence_attr_not_fact, fact, error,
    "evidence claims {detail}, which is not a FACT; only cite attributes listed for object {object}").

% -----------------------------------------------------------------------------
% Evidence: relations
% -----------------------------------------------------------------------------
% An evidence predicate must be in the ontology's relation vocabulary.
violation(evidence_unknown_predicate, 0, I, R) :- cand_evidence_rel(I, R, _), not vocab(relation, R).
violation_kind(evidence_unknown_predicate, fact, error,
    "evidence relation predicate {detail} (subject {object}) is not a relation of the ontology").

% An evidence relation must be a FACT.
violation(evidence_rel_not_fact, 0, I, rel(I, R, J)) :-
    cand_evidence_rel(I, R, J), known(I), known(J), vocab(relation, R), not rel(I, R, J).
violation_kind(evidence_rel_not_fact, fact, error,
    "evidence claims {detail}, which is not a FACT; cite only rel(...) atoms from the FACT set").
