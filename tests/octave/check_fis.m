% check_fis(DIR): the fuzzy-logic-toolkit's readfis + evalfis on every FIS file pamctl exported
% (docs/interop.md, "Fuzzy systems"), against pamctl's own values and fuzzylite's at the same
% points. DIR is what pamctl_fis_points (tests/octave/fis_points.cpp) wrote: DIR/systems.txt
% lists "<case>/<system>"; DIR/<case>/fuzzy/<system>.fis is the file, DIR/<case>/points/<system>.csv
% the points (the inputs, then pamctl, fuzzylite_fll, fuzzylite_fis).
%
% The error of a system: max over its points of |evalfis - reference|, divided by max |pamctl|
% over the same points (1 if that is 0). Every system must agree with each reference to 1e-12;
% a file readfis or evalfis refuses fails. Prints one line per system and the worst per case and
% kind (F, B, H, U), then errors (exit 1) when any failed.
function check_fis(dir)
  pkg load fuzzy-logic-toolkit
  tol = 1e-12;
  names = strsplit(strtrim(fileread(fullfile(dir, 'systems.txt'))), "\n");
  failed = {};
  worst = struct();
  for k = 1:numel(names)
    name = strtrim(names{k});
    parts = strsplit(name, '/');
    [kase, sys] = deal(parts{1}, parts{2});
    key = [strrep(kase, '-', '_') '__' sys(1)];
    P = dlmread(fullfile(dir, kase, 'points', [sys '.csv']), ',', 1, 0);
    n = columns(P) - 3;
    X = P(:, 1:n);
    ref = P(:, n + 1:n + 3);  % pamctl, fuzzylite (FLL), fuzzylite (FIS)
    scale = max(abs(ref(:, 1)));
    if scale == 0, scale = 1; end
    try
      fis = readfis(fullfile(dir, kase, 'fuzzy', [sys '.fis']));
      y = evalfis(X, fis);
      err = max(abs(y - ref), [], 1) / scale;
      if any(!isfinite(y)), err(:) = Inf; end
      printf('%-24s %-5s %5d rules %4d points  agg %-4s  |octave - pamctl| %.2g  - fuzzylite FLL %.2g  - FIS %.2g\n', ...
             kase, sys, numel(fis.rule), rows(X), fis.aggMethod, err(1), err(2), err(3));
      e = max(err);
    catch ex
      printf('%-24s %-5s refused by the toolkit: %s\n', kase, sys, strtrim(ex.message));
      e = Inf;
    end
    if !isfield(worst, key) || e > worst.(key), worst.(key) = e; end
    if !(e <= tol), failed{end + 1} = name; end
  end
  printf('worst per case and kind (relative to max |pamctl|):\n');
  keys = fieldnames(worst);
  for k = 1:numel(keys)
    printf('  %-34s %.2g\n', keys{k}, worst.(keys{k}));
  end
  if !isempty(failed)
    error('check_fis: %d of %d systems disagree beyond %g or are refused: %s', numel(failed), numel(names), tol, ...
          strjoin(failed, ', '));
  end
  printf('check_fis: all %d systems agree to %g\n', numel(names), tol);
end
