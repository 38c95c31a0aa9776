"""``holorender view``: the interactive viewer's web server and page (see :mod:`.server`)."""
