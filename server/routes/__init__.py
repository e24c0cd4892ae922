"""HTTP routes: thin functions that parse, call one service, and shape the answer."""
