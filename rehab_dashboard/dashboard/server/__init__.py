"""The dashboard's doors: who may reach the server (``access``), the guards on what clients send
(``guards``, ``uploads``), the recompute pool (``pool``) and the check of viser's internals at
start (``internals``). Every use of viser's and websockets' private names is in this room,
wrapped so that a changed internal stops the server at start instead of dropping a check."""

__all__: list[str] = []
