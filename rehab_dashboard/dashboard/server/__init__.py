"""The dashboard's doors: who may reach the server (``access``), the guards on what clients send
(``guards``, ``uploads``) and the recompute pool (``pool``). Every use of viser's and websockets' private names is here, wrapped so that a changed
internal stops the server at start instead of dropping a check."""

__all__: list[str] = []
