"""Teaching: the service the routes call, the sessions' learners (in this process or in worker
processes), what the API shows of a session, and importing an exported one."""
