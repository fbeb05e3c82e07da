// Placeholder: the real page comes from the live-web branch (issue 22). Prints the events.
const log = document.getElementById("log");
fetch("meta").then((r) => r.json()).then((m) => {
  log.textContent = JSON.stringify(m) + "\n";
  if (m.mode !== "live") return;
  const es = new EventSource("stream");
  es.addEventListener("frame", (e) => { log.textContent = e.data.slice(0, 2000); });
  es.addEventListener("end", (e) => { log.textContent += "\nend " + e.data; es.close(); });
});
