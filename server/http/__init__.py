"""HTTP: the FastAPI app and its routes. Routes translate HTTP into calls on the teaching
service and back; nothing here learns or stores."""
