% check_log_mat(DIR): Octave's own reader against pamctl's log.mat (docs/interop.md, "MAT files").
% Loads DIR/log.mat and DIR/log.csv and checks the Simulink structures with time: sizes, labels,
% every value of the groups e, q and tau/u equal to the CSV's columns, the metrics struct and the
% config string. Exits non-zero (error) on the first mismatch. Run by scripts/test.sh when
% Debian's octave is installed:  octave --no-gui --quiet --eval "check_log_mat('DIR')"
function check_log_mat(dir)
  m = load(fullfile(dir, 'log.mat'));
  fid = fopen(fullfile(dir, 'log.csv'));
  header = strsplit(fgetl(fid), ',');
  fclose(fid);
  data = dlmread(fullfile(dir, 'log.csv'), ',', 1, 0);
  n = rows(data);
  col = @(name) data(:, find(strcmp(header, name), 1));
  assert(isfield(m, 'e') && isfield(m, 'q') && isfield(m, 'metrics') && isfield(m, 'config'), ...
         'log.mat lacks e, q, metrics or config');
  if isfield(m, 'tau'), cmd = 'tau'; else, cmd = 'u'; end
  groups = {'e', 'q', cmd};
  for g = 1:numel(groups)
    s = m.(groups{g});
    assert(isequal(size(s.time), [n 1]), '%s.time is %dx%d, expected %dx1', groups{g}, rows(s.time), columns(s.time), n);
    assert(isequal(s.time, col('t')), '%s.time differs from the CSV column t', groups{g});
    labels = s.signals.labels;
    assert(iscell(labels) && numel(labels) == columns(s.signals.values), '%s.signals.labels', groups{g});
    assert(s.signals.dimensions == numel(labels), '%s.signals.dimensions', groups{g});
    assert(rows(s.signals.values) == n, '%s.signals.values has %d rows', groups{g}, rows(s.signals.values));
    for k = 1:numel(labels)
      assert(isequal(s.signals.values(:, k), col(labels{k})), '%s: column %s differs from the CSV', groups{g}, labels{k});
    end
  end
  joints = numel(m.e.signals.labels);
  for f = {'rmse', 'max_abs_e', 'iae', 'energy'}
    assert(isequal(size(m.metrics.(f{1})), [1 joints]), 'metrics.%s is not 1 x %d', f{1}, joints);
  end
  e1 = col('e1');
  w = col('t') >= m.metrics.window_from & col('t') <= m.metrics.window_to;
  assert(abs(m.metrics.max_abs_e(1) - max(abs(e1(w)))) <= 1e-15, 'metrics.max_abs_e(1) is not max |e1| in the window');
  assert(ischar(m.config) && ~isempty(strfind(m.config, 'controller:')), 'config is not the effective YAML');
  printf('octave: %s/log.mat: %d samples, groups e, q, %s equal to log.csv; metrics and config ok\n', dir, n, cmd);
end
