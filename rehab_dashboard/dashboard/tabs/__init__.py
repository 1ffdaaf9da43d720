"""The optional tabs of the sidebar: the session library (``sessions``) and cohorts
(``cohort``)."""

__all__: list[str] = []
