"""Who is asking, and may they (Jupyter Server's two small interfaces, kept apart): the
`identity.IdentityProvider` turns a request's credentials (the sign-in cookie, an
``Authorization: Bearer`` token, the URL token a loopback server prints) into an account; the
`authorizer.Authorizer` says what that account may do with a session. The HTTP room asks both,
once, in the dependency every route passes through (`server.http.access`)."""
