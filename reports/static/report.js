// mhbench report: sortable tables and the scenario filter. Plain JavaScript, no dependencies.
// It only reorders and hides existing rows; it never builds HTML from data.
"use strict";

(function () {
  function sortValue(row, index, type) {
    const cell = row.cells[index];
    if (!cell) {
      return null;
    }
    const raw = cell.hasAttribute("data-sort") ? cell.getAttribute("data-sort") : cell.textContent;
    if (type === "number") {
      if (raw.trim() === "") {
        return null;
      }
      const v = Number(raw);
      return Number.isNaN(v) ? null : v;
    }
    return raw;
  }

  function compare(a, b, type) {
    if (type === "number") {
      return a < b ? -1 : a > b ? 1 : 0;
    }
    return a.localeCompare(b, undefined, { numeric: true, sensitivity: "base" });
  }

  function sortTable(table, index) {
    const headers = Array.from(table.tHead.rows[0].cells);
    const th = headers[index];
    const type = th.dataset.type || "text";
    const first = th.dataset.order === "desc" ? "descending" : "ascending";
    const now = th.getAttribute("aria-sort");
    const dir = now === first ? (first === "ascending" ? "descending" : "ascending") : first;
    const sign = dir === "ascending" ? 1 : -1;
    const body = table.tBodies[0];
    const rows = Array.from(body.rows).map(function (row, i) {
      return { row: row, i: i, v: sortValue(row, index, type) };
    });
    rows.sort(function (a, b) {
      if (a.v === null || b.v === null) {
        // missing values go last whatever the direction
        return a.v === b.v ? a.i - b.i : a.v === null ? 1 : -1;
      }
      return sign * compare(a.v, b.v, type) || a.i - b.i;
    });
    headers.forEach(function (h) {
      h.removeAttribute("aria-sort");
    });
    th.setAttribute("aria-sort", dir);
    rows.forEach(function (r) {
      body.appendChild(r.row);
    });
  }

  // data-filter-table names a table, or an element holding several (one per protocol)
  function filterTable(select) {
    const table = document.getElementById(select.dataset.filterTable);
    if (!table) {
      return;
    }
    let shown = 0;
    table.querySelectorAll("tbody tr").forEach(function (row) {
      const keep = select.value === "" || row.dataset.scenario === select.value;
      row.hidden = !keep;
      shown += keep ? 1 : 0;
    });
    const count = document.getElementById(table.id + "-count");
    if (count) {
      count.textContent = shown + " shown";
    }
  }

  function init() {
    document.querySelectorAll("table.sortable").forEach(function (table) {
      Array.from(table.tHead.rows[0].cells).forEach(function (th, index) {
        const target = th.querySelector("button") || th;
        target.addEventListener("click", function () {
          sortTable(table, index);
        });
      });
    });
    document.querySelectorAll("select[data-filter-table]").forEach(function (select) {
      select.addEventListener("change", function () {
        filterTable(select);
      });
      filterTable(select);
    });
  }

  if (document.readyState === "loading") {
    document.addEventListener("DOMContentLoaded", init);
  } else {
    init();
  }
})();
