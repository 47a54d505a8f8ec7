"""The web page: see, draw and edit borders, and watch a teaching live (``vborders serve``).

``server`` is the Starlette app on uvicorn (imported only when a page is served); ``backend``
binds it either to a workspace (the editor) or to a running ``TeachingService`` (live teaching);
``security`` holds the token and the Host/Origin checks; ``static`` the plain HTML/JS page.
"""
