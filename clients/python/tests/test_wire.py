"""What atomd puts on the wire, read below gRPC's C++ stack.

- A malformed message inside a stream ends the stream with INVALID_ARGUMENT (it used to end
  with OK, the rest of the requests dropped): raw request bytes through grpcio with no
  serializer.
- The grpc-message trailer carries no leading or trailing whitespace (nghttp2-based clients,
  Node's among them, drop such a header and show an empty message): a raw HTTP/2 call with the
  pure-Python h2 library, which reads the trailer exactly as sent.
"""

import socket
import struct
import urllib.parse

import grpc
import h2.config
import h2.connection
import h2.events
import pytest

from atom_gym import _proto

env_pb2 = _proto.env_pb2
env_pb2_grpc = _proto.env_pb2_grpc


def _create_env(channel):
    stub = env_pb2_grpc.EnvServiceStub(channel)
    response = stub.CreateEnv(env_pb2.CreateEnvRequest(name="exchange"), timeout=20)
    stub.Reset(env_pb2.ResetRequest(env_id=response.env_id, seed=0), timeout=20)
    return stub, response.env_id


def test_a_malformed_message_inside_a_stream_ends_it_with_invalid_argument(address):
    with grpc.insecure_channel(address) as channel:
        stub, env_id = _create_env(channel)
        step = env_pb2.StepRequest(env_id=env_id, action=[0.1, 0.0]).SerializeToString()
        raw_stream = channel.stream_stream("/atom.v1.EnvService/StepStream")  # bytes in, bytes out
        # Field 1 (env_id) declared as 100 bytes long with 2 present: not a parseable StepRequest.
        malformed = b"\x0a\x64ab"
        responses = raw_stream(iter([step, malformed, step, step]), timeout=20)
        received = []
        with pytest.raises(grpc.RpcError) as info:
            for response in responses:
                received.append(env_pb2.StepResponse.FromString(response))
        assert info.value.code() == grpc.StatusCode.INVALID_ARGUMENT
        assert "message 2 of the stream is not a valid atom.v1.StepRequest" in info.value.details()
        assert len(received) == 1 and received[0].step == 1
        stub.CloseEnv(env_pb2.CloseEnvRequest(env_id=env_id), timeout=20)


def _raw_grpc_call(address, path, message_bytes):
    """One unary gRPC call over plaintext HTTP/2; returns the response headers and trailers."""
    host, port = address.rsplit(":", 1)
    sock = socket.create_connection((host, int(port)), timeout=20)
    conn = h2.connection.H2Connection(config=h2.config.H2Configuration(client_side=True))
    conn.initiate_connection()
    stream_id = conn.get_next_available_stream_id()
    conn.send_headers(stream_id, [
        (":method", "POST"), (":scheme", "http"), (":path", path), (":authority", address),
        ("content-type", "application/grpc"), ("te", "trailers"),
    ])
    conn.send_data(stream_id, struct.pack(">?I", False, len(message_bytes)) + message_bytes, end_stream=True)
    sock.sendall(conn.data_to_send())
    headers = {}
    while True:
        data = sock.recv(65536)
        assert data, "the server closed the connection before the call ended"
        for event in conn.receive_data(data):
            if isinstance(event, (h2.events.ResponseReceived, h2.events.TrailersReceived)):
                for name, value in event.headers:
                    headers[name.decode()] = value.decode()
                if isinstance(event, h2.events.TrailersReceived) or event.stream_ended:
                    sock.close()
                    return headers
            elif isinstance(event, h2.events.DataReceived):
                conn.acknowledge_received_data(event.flow_controlled_length, event.stream_id)
        sock.sendall(conn.data_to_send())


@pytest.mark.parametrize("text", ["agents {", "name: 'x'\n   ", "\t"])
def test_the_grpc_message_trailer_has_no_surrounding_whitespace(address, text):
    request = env_pb2.CreateEnvRequest(scenario_text=text).SerializeToString()
    headers = _raw_grpc_call(address, "/atom.v1.EnvService/CreateEnv", request)
    assert headers.get("grpc-status") == str(grpc.StatusCode.INVALID_ARGUMENT.value[0])
    message = urllib.parse.unquote(headers.get("grpc-message", ""))  # gRPC percent-encodes it
    assert message, headers
    assert message == message.strip(), repr(message)
