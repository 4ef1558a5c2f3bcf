/* The closed form of occlusion beside a wall of height h standing on the receiver: from
 * distance d, the wall hides the part of the cosine-weighted hemisphere below the elevation
 * of its top edge, (1 - d / sqrt(d^2 + h^2)) / 2 (the form factor of an infinite strip). */
surface wallocclusion(float height = 1)
{
    float d = abs(xcomp(P));
    float occ = 0.5 * (1 - d / sqrt(d * d + height * height));
    Ci = 1 - occ;
    Oi = 1;
}
