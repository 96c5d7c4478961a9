"""Reading and checking a posted form: the errors the server answers with, the body limit.

Every refusal is a ``FormError`` with its HTTP status (400 a malformed or incomplete form,
403 not this participant's, 409 a replay, 413 too big, 415 not a form, 422 a value out of
range) and a sentence for the participant; nothing is stored for it.
"""

from __future__ import annotations

import urllib.parse

__all__ = ["MAX_BODY", "BodyLimit", "FormError", "expect_form", "integer_field", "parse_form"]

#: The largest request body accepted, in bytes (a form here is well under 1 KiB).
MAX_BODY = 16 * 1024


class FormError(Exception):
    """A request the server refuses: its HTTP status and a message for the participant."""

    def __init__(self, status: int, message: str) -> None:
        super().__init__(message)
        self.status = status


def parse_form(body: bytes) -> dict[str, str]:
    """An urlencoded body as a dict; a field given twice or bytes not UTF-8: 400."""
    try:
        pairs = urllib.parse.parse_qsl(body.decode("utf-8"), keep_blank_values=True,
                                       strict_parsing=bool(body), max_num_fields=40)
    except (UnicodeDecodeError, ValueError) as error:
        raise FormError(400, f"The form could not be read ({error}).") from None
    fields: dict[str, str] = {}
    for name, value in pairs:
        if name in fields:
            raise FormError(400, f"The field '{name[:40]}' was sent twice.")
        fields[name] = value
    return fields


def expect_form(action: str | None, wanted: str, fields: dict[str, str], names: set[str]) -> None:
    """400 unless the form is ``wanted`` with exactly the fields ``names``."""
    if action != wanted:
        raise FormError(400, f"This page takes the form '{wanted}', not '{str(action)[:40]}'.")
    missing = sorted(names - fields.keys())
    if missing:
        raise FormError(400, f"Please answer every item: {', '.join(missing)} is missing.")
    extra = sorted(fields.keys() - names)
    if extra:
        raise FormError(400, f"Unexpected field '{extra[0][:40]}' in the form.")


def integer_field(text: str, what: str, low: int, high: int) -> int:
    """``text`` as an integer from ``low`` to ``high``; 422 otherwise."""
    if not (text.isascii() and text.isdigit() and low <= int(text) <= high):
        raise FormError(422, f"{what}: choose a value from {low} to {high} "
                             f"(the form sent '{text[:20]}').")
    return int(text)


class BodyLimit:
    """ASGI middleware: 413 for a request body over ``limit`` bytes, declared or streamed.

    The body is read here, at most ``limit`` bytes of it, before the application sees the
    request, and then handed on whole.
    """

    def __init__(self, app, limit: int, error_page) -> None:
        self.app, self.limit, self.error_page = app, limit, error_page

    async def __call__(self, scope, receive, send) -> None:
        """Pass the request on, or answer 413 when its body is too big."""
        if scope["type"] != "http" or scope["method"] in ("GET", "HEAD"):
            await self.app(scope, receive, send)
            return
        declared = dict(scope["headers"]).get(b"content-length", b"0")
        too_big = self.error_page(413, f"A request body may have at most {self.limit} bytes.")
        if not declared.isdigit() or int(declared) > self.limit:
            await too_big(scope, receive, send)
            return
        chunks, size = [], 0
        while True:
            message = await receive()
            if message["type"] == "http.disconnect":
                return
            chunks.append(message.get("body", b""))
            size += len(chunks[-1])
            if size > self.limit:
                await too_big(scope, receive, send)
                return
            if not message.get("more_body", False):
                break
        body, handed = b"".join(chunks), False

        async def replay():
            nonlocal handed
            if handed:
                return await receive()
            handed = True
            return {"type": "http.request", "body": body, "more_body": False}

        await self.app(scope, replay, send)
