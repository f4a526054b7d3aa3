"""The review stage: everything a report shows, computed once into typed results (between ``design``
and ``report``): the decision (:mod:`.decision`) and the tolerance boxes (:mod:`.robustness`)."""
