"""A static file server for the built site, as a host would serve it, plus the two headers that
make the page cross-origin isolated (COOP same-origin, COEP require-corp; CORP on every file),
which a run needs to share its envs across workers (SharedArrayBuffer). `--plain` leaves them
out: a host that cannot send headers (GitHub Pages), where the page's service worker (sw.js)
adds them instead.

Usage: python3 scripts/static_server.py DIR PORT [--plain]   (listens on 127.0.0.1 only)
"""

import functools
import http.server
import sys

ISOLATING = {
    "Cross-Origin-Opener-Policy": "same-origin",
    "Cross-Origin-Embedder-Policy": "require-corp",
    "Cross-Origin-Resource-Policy": "same-origin",
}


class Handler(http.server.SimpleHTTPRequestHandler):
    extensions_map = {**http.server.SimpleHTTPRequestHandler.extensions_map, ".wasm": "application/wasm", ".js": "text/javascript"}
    isolate = True

    def end_headers(self):
        if self.isolate:
            for k, v in ISOLATING.items():
                self.send_header(k, v)
        super().end_headers()


def main(argv):
    args = [a for a in argv if not a.startswith("--")]
    flags = {a for a in argv if a.startswith("--")}
    if len(args) != 2 or not args[1].isdigit() or flags - {"--plain"}:
        sys.exit(f"usage: static_server.py DIR PORT [--plain]; got {' '.join(argv) or 'nothing'}")
    directory, port = args[0], int(args[1])
    handler = functools.partial(type("H", (Handler,), {"isolate": "--plain" not in flags}), directory=directory)
    server = http.server.ThreadingHTTPServer(("127.0.0.1", port), handler)
    kind = "plain" if "--plain" in flags else "cross-origin isolating"
    print(f"serving {directory} at http://127.0.0.1:{port}/ ({kind})", flush=True)
    server.serve_forever()


if __name__ == "__main__":
    main(sys.argv[1:])
