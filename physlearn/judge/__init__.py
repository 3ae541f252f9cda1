"""Judgements at people's budget: agents play held-out worlds for one trial, a learner reads their frames
(``physlearn experiment judge``; docs/judgements.md)."""
