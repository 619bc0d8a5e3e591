"""Pure conversion functions between ROS 2 messages and the core's numpy arrays.

Nothing here owns a node, a publisher or a thread; every function takes messages or
arrays and returns the other, raising :class:`msg_adapters.errors.AdapterError`
(naming the field and the reason) for malformed input.
"""
