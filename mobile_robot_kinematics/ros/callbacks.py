"""
Callbacks that never take the node down, and service answers sent later.

Any node on the graph may call the simulator's services and publish on its topics. A callback
wrapped here turns an exception it did not expect into one log line (throttled) and, for a
service, the standard's error result; the executor keeps spinning. A service callback may
return a ``DeferredResponse`` and answer when its work is done (rclcpp's deferred responses).
"""

import traceback


def describe(error):
    """Return an exception in a few words for a message: its type and a short message."""
    text = str(error).splitlines()[0][:200] if str(error) else ''
    return f'{type(error).__name__}: {text}' if text else type(error).__name__


def where(error):
    """Return the innermost file:line of the package where ``error`` was raised, or ''."""
    for frame in reversed(traceback.extract_tb(error.__traceback__)):
        if 'mobile_robot_kinematics' in frame.filename:
            return f' at {frame.filename.rsplit("/", 1)[-1]}:{frame.lineno}'
    return ''


def failed(response, message):
    """Fill ``response`` as refused: the standard's OPERATION_FAILED, or success=False."""
    result = getattr(response, 'result', None)
    if result is not None and hasattr(result, 'error_message'):
        result.result = type(result).RESULT_OPERATION_FAILED  # simulation_interfaces' Result
        result.error_message = message
    elif hasattr(response, 'success'):
        response.success, response.message = False, message
    return response


class DeferredResponse:
    """A response sent after the callback returned: ``send(response)`` when it is ready."""

    def __init__(self):
        """Nothing to send yet, nowhere to send it yet."""
        self._send = self._response = None

    def bind(self, send):
        """Take the function that sends the response (with the request's header)."""
        self._send = send
        if self._response is not None:
            send(self._response)

    def send(self, response):
        """Send the response now, or as soon as the executor bound it."""
        if self._send is None:
            self._response = response
        else:
            self._send(response)


def guarded_service(node, srv_type, name, callback):
    """
    Create a service whose callback returns the response or a DeferredResponse; never raises.

    An exception becomes OPERATION_FAILED with its type and message, and one error line.
    """
    def call(request, response):
        try:
            return callback(request, response)
        except Exception as error:  # noqa: B902 - any request may be hostile: answer, go on
            message = f'{name}: unexpected {describe(error)}'
            node.get_logger().error(message + where(error), throttle_duration_sec=1.0)
            return failed(srv_type.Response(), message)
    service = node.create_service(srv_type, name, call)
    send = service.send_response

    def send_response(response, header):
        if isinstance(response, DeferredResponse):
            response.bind(lambda ready: send(ready, header))
        else:
            send(response, header)
    service.send_response = send_response  # both executors call it through the attribute
    return service


def guarded(node, callback, what):
    """Return ``callback`` for a subscription: an exception is one warning, the message dropped."""
    def call(*args):
        try:
            return callback(*args)
        except Exception as error:  # noqa: B902 - any message may be hostile: drop it, go on
            node.get_logger().warning(f'dropped a message on {what}: {describe(error)}'
                                      + where(error), throttle_duration_sec=1.0)
            return None
    return call
