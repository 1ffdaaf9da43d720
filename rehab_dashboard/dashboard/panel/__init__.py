"""The sidebar and the plots of one tab: the controls, the rule table, the player, the status
line, the summary and the plots panel, composed by ``sidebar``."""

__all__: list[str] = []
