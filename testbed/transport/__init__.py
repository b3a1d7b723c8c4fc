"""Transport at the edge: the one UDP layer (``udp.Endpoint``) and the ``endpoints.json`` format.

Processes never touch raw sockets or bytes: they send and receive ``testbed.protocol`` messages
through an ``Endpoint``.
"""

from testbed.transport.endpoints import EndpointInfo, read_endpoints, write_endpoints
from testbed.transport.udp import Datagram, Endpoint

__all__ = ["Datagram", "Endpoint", "EndpointInfo", "read_endpoints", "write_endpoints"]
