# error: expect\[1\]\.metric: no run of this scenario has the metric 'robots\.\*\.contact'; did you mean robots\.\*\.contacts
robots:
  - {id: r0, pose: [1, 1, 0]}
expect:
  - {metric: robots.r0.contacts, op: "==", value: 0}
  - {metric: robots.*.contact, op: "==", value: 0}
