"""One router per concern; each route is thin over :class:`service.ops.Service`."""
