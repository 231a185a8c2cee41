// babble's JSON API (/api/openapi.json) as the page calls it: the access
// token from the page's address, when the server was started with one.

export const token = new URLSearchParams(location.search).get("token");

/** Calls `method path` with `body` as JSON; throws the server's error, naming its field. */
export async function api(method, path, body) {
  const headers = { "content-type": "application/json" };
  if (token) headers.authorization = `Bearer ${token}`;
  const res = await fetch(`/api${path}`, { method, headers, body: body === undefined ? undefined : JSON.stringify(body) });
  const text = await res.text();
  const data = text ? JSON.parse(text) : null;
  if (!res.ok) throw new Error(data && data.error ? (data.field ? `${data.field}: ${data.error}` : data.error) : res.statusText);
  return data;
}

/** The stream's WebSocket URL for experiment `id`. */
export function streamUrl(id) {
  const proto = location.protocol === "https:" ? "wss" : "ws";
  return `${proto}://${location.host}/api/experiments/${encodeURIComponent(id)}/stream${token ? `?token=${encodeURIComponent(token)}` : ""}`;
}
