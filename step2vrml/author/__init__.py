"""The authoring page (`step2vrml author`): a local HTTP server in, the original platform's interactive editor in a browser out.

`avatars.py` loads avatars and builds the joint menu, `api.py` answers the
JSON requests (avatar, named direction, compile, examples), `server.py` is
the threaded http.server around them; the page itself is
templates/author.html.j2 with templates/static/author.js and author.css.
"""
