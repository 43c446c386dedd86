"""A limit on the size of what a client uploads, enforced while the upload arrives."""

from __future__ import annotations

from collections.abc import Callable

__all__ = ["limit_uploads"]


def limit_uploads(server, limit: int, refused: Callable[[int], None]) -> None:
    """Drop an upload to ``server`` as soon as its declared or received size exceeds ``limit``
    bytes, and call ``refused(size)``.

    viser buffers every part of an upload in memory until the last one arrives; the upload
    callbacks check the size too, but that comes too late to protect the server's memory.
    (viser has no public hook for this: the handlers sit beside its own.)
    """
    from viser import _messages as msgs

    gui = server.gui
    states = gui._current_file_upload_states

    def refuse(uuid: str, size: int) -> None:
        if states.pop(uuid, None) is not None:
            refused(size)

    def on_start(client_id, message) -> None:
        if message.size_bytes > limit:
            refuse(message.transfer_uuid, int(message.size_bytes))

    def on_part(client_id, message) -> None:
        state = states.get(message.transfer_uuid)
        if state is not None and state["transferred_bytes"] > limit:
            refuse(message.transfer_uuid, int(state["transferred_bytes"]))

    gui._websock_interface.register_handler(msgs.FileTransferStartUpload, on_start)
    gui._websock_interface.register_handler(msgs.FileTransferPart, on_part)
