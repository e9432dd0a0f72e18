{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}

function s = {{ name }}_rsf_reset()
%{{ name | upper }}_RSF_RESET  The zero state of the discretized robust state feedback.
s = struct();
s.xc = zeros({% if robust %}{{ robust.order }}{% else %}0{% endif %}, 1);
end
